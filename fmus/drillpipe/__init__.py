"""Drill pipe: axial and torsional wave PDEs in Riemann invariants (chapter 5)."""
