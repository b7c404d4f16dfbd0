"""The lowest wing: infrastructure every other wing may use and that imports
nothing of ours -- errors and exit statuses, files written whole, number
arguments, progress lines, the VCD writer (docs/architecture.md)."""
