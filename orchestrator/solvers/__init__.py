"""Monolithic solvers: the components' kernels stepped in one loop (the co-simulation's oracle)."""
