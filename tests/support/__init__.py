"""Test support code: the independent checker of mining guarantees (`mining_checks`) and the
shared hypothesis strategies (`strategies`). Importable as `support.*` because pytest puts
tests/ on sys.path; the package itself never imports it."""
