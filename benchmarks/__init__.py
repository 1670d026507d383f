"""Benchmark reference points (not used by the library)."""
