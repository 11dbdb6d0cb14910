"""Running the ``armlab`` command line in-process for the command-line tests."""

from armlab.cli.main import main


def run(capsys, *argv):
    """(exit status, stdout, stderr) of ``armlab ARGV``, argparse's exits included."""
    try:
        status = main([str(a) for a in argv])
    except SystemExit as exit_:
        status = exit_.code
    captured = capsys.readouterr()
    return status, captured.out, captured.err
