"""The `navlearn` command line: parse arguments, build configs, call the library."""
