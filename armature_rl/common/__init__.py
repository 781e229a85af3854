"""What every room of the engine shares: its error type, small value checks, presets on disk, the safe
writer, the BLAS thread limit.

May import: nothing of the engine (numpy and the standard library only).
"""
