"""One module per `pmeds-ros` verb. Each defines HELP (one line for `pmeds-ros --help`),
DESCRIPTION (for `pmeds-ros VERB --help`), `add_arguments(parser)` and
`execute(args) -> exit status`. A new verb is one module here plus its name below."""

COMMANDS = ("run", "serve", "play", "analyze", "sweep", "modes", "design", "topic", "view", "bench", "tables")
