"""The CLI's subcommands besides `run`, one module each."""
