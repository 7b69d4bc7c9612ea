"""`python -m jamsweep.cli`: the same as the `jamsweep` command."""

from jamsweep.cli import main

main()
