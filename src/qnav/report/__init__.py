"""Reports assembled from the library: the end-to-end demo, the reproduction report and the
figures of a suite run."""
