"""Bit-rock interface: cutting and wear-flat laws (chapters 3-5) and the depth of cut."""
