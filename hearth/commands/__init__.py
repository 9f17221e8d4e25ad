"""One module per `hearth` command: build_parser() and main(argv)."""
