"""Built-in target files (``--target NAME``)."""
