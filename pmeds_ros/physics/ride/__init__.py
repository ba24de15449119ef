"""Ride comfort: Sperling index, RMS, peak and displacement per measuring point (metrics)
and the ISO 2631-1 / EN 12299 frequency weightings (weighting)."""
