"""The qnav test suite: one package per folder, mirroring src/qnav."""
