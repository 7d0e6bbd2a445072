"""Output folders, checked before any work: one line saying what is wrong, not a traceback
half-way through."""
import os
import tempfile


def writable_folder(path, option="--out"):
    """Create the folder ``path`` if it is missing and check that files can be written in
    it; ValueError naming ``option`` and saying what is wrong otherwise (a file where the
    folder should be, a read-only or otherwise unwritable place)."""
    if os.path.exists(path) and not os.path.isdir(path):
        raise ValueError("%s %s is a file, not a folder: name a folder (it is created if "
                         "missing)" % (option, path))
    try:
        os.makedirs(path, exist_ok=True)
        # Written for real: permission bits do not stop root, a read-only mount does, and
        # access() does not tell.
        tempfile.NamedTemporaryFile(dir=path, prefix=".write-test-").close()
    except OSError as error:
        raise ValueError("%s %s: cannot write there (%s): choose a writable folder"
                         % (option, path, error.strerror or error)) from None
    return path
