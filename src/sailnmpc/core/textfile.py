"""Reading the text files people write (scenario TOML, wind CSV): UTF-8, byte-order mark allowed."""

from __future__ import annotations

from pathlib import Path


def read_text(path: Path, label: str) -> str:
    """The file's text, decoded as UTF-8 (a leading byte-order mark is dropped).

    Parameters
    ----------
    path : Path
        The file.
    label : str
        What a message starts with (the file, or the field and the file).

    Raises
    ------
    ValueError
        One line, ``LABEL: cannot read: REASON`` or ``LABEL: not UTF-8 text (byte N)``.
    """
    try:
        return Path(path).read_bytes().decode("utf-8-sig")
    except OSError as err:
        raise ValueError(f"{label}: cannot read: {err.strerror or err}") from None
    except UnicodeDecodeError as err:
        raise ValueError(f"{label}: not UTF-8 text (byte {err.start})") from None
