"""Position sensors of the plant side: what a real sensor reports of the true angle."""
