"""Reports assembled from the library: the end-to-end demo (and, later, the reproduction report)."""
