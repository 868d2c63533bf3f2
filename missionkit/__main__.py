"""``python -m missionkit`` and the ``missionkit`` command."""


def main() -> None:
    """The CLI, imported here: a Ctrl-C while Python imports it (its first tenths of a
    second) exits 130, as one during a command does, not in a traceback."""
    try:
        from missionkit.cli import main as cli_main
    except KeyboardInterrupt:
        raise SystemExit(130) from None
    cli_main()


if __name__ == "__main__":
    main()
