from tpsopt.cli import entry

entry()
