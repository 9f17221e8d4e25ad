"""executor service: predictions into robot tasks (see README.md)."""
