"""The ``qnav`` command line. It parses arguments, calls the library and prints: nothing more."""
