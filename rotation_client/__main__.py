"""``python -m rotation_client``: the ``rotations`` command line."""

from rotation_client.cli import entry_point

entry_point()
