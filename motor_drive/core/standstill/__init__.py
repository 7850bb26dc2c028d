"""Standstill position detection, Persson ch. 5 (MAM on ironless motors, §5.4)."""
