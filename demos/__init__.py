"""Demo scripts: each has a ``render(out_dir)`` function and runs as a module."""
