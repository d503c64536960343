"""``python -m copterlab``: the ``copterlab`` command line."""

from copterlab.cli import main

if __name__ == "__main__":
    main()
