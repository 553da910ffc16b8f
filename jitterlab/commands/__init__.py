"""One module per `jitterlab` subcommand (see docs/contracts.md, section 2)."""
