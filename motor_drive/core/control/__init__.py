"""Current, position and LQ design blocks, Persson §3.3-3.4, §6.5."""
