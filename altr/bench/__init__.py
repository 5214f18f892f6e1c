"""Benchmarks of the native core against the tools VLN code usually relies on
(`python -m altr.bench <name>`, names in `altr.bench.__main__.BENCHMARKS`)."""
