"""Lumped bottom-hole assembly, benchmark (BM) or with the AST (5.17-5.24)."""
