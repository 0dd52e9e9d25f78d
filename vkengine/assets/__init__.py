"""Data files the engine ships (the overlay's font atlas) and the scripts that make them."""
