"""One module per subcommand: NAME, HELP, configure(parser), run(args) -> exit status."""
