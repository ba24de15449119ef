"""Benchmark helpers run as processes of their own (the bare transport chain)."""
