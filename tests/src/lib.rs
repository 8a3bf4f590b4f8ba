//! End-to-end tests of the running `pourlab` binary live in `tests/tests/`.
