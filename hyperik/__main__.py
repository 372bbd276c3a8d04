from hyperik.cli.main import run

run()
