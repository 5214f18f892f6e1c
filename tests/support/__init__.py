"""Test support code: the independent checker of mining guarantees (`mining_checks`), the
shared hypothesis strategies (`strategies`), the pinned smoke-run training (`pinned`, its
records in pinned_runs/) and the skip-or-fail rule for files from beside the checkout
(`shared`). Importable as `support.*` because pytest puts tests/ on sys.path; the package
itself never imports it."""
