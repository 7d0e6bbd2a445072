"""Small file systems of a test's own (tmpfs, mounted as root): a full disk, a read-only
folder. Root ignores permission bits, so only a real mount makes a folder fail for it."""
import contextlib
import subprocess

import pytest


@contextlib.contextmanager
def tmpfs(path, size="3m", read_only=False):
    """Mount a tmpfs of ``size`` on the folder ``path`` (created) for the block; skip the
    test where mounting is not allowed (not root)."""
    path.mkdir(parents=True, exist_ok=True)
    options = "size=%s%s" % (size, ",ro" if read_only else "")
    mounted = subprocess.run(["mount", "-t", "tmpfs", "-o", options, "tmpfs", str(path)],
                             capture_output=True, text=True)
    if mounted.returncode != 0:
        pytest.skip("cannot mount a tmpfs (needs root): %s" % mounted.stderr.strip())
    try:
        yield path
    finally:
        subprocess.run(["umount", "--lazy", str(path)], check=False)
