"""Showing a run's figures and animations inline in a notebook (and their paths in a script).

The tutorials are notebooks and scripts at once (jupytext pairs): in a Jupyter kernel a run's PNG,
GIF or MP4 is displayed in the page; run as a script, the same cell prints where the file is.
"""

from __future__ import annotations

import base64
from pathlib import Path

#: the names a run's animation may have, in the order looked for (mp4 when matplotlib finds ffmpeg)
ANIMATION_NAMES = ("animation.mp4", "animation.gif")


def in_notebook() -> bool:
    """True in a Jupyter kernel (a notebook), False in a plain script or an IPython terminal."""
    try:
        from IPython import get_ipython
    except ImportError:  # no IPython: a plain script
        return False
    shell = get_ipython()
    return shell is not None and getattr(shell, "kernel", None) is not None


def show_file(path: str | Path, what: str) -> None:
    """Show an image (PNG, GIF) or a video (MP4) inline in a notebook, and print ``what`` and its path
    (or that it was not written)."""
    path = Path(path)
    if not path.exists():
        print(f"{what}: not written ({path})")
        return
    if in_notebook():
        from IPython.display import HTML, Image, Video, display

        if path.suffix == ".gif":  # as HTML, which every front end (and the documentation site) shows animated
            data = base64.b64encode(path.read_bytes()).decode("ascii")
            display(HTML(f'<img src="data:image/gif;base64,{data}" alt="{what}">'))
        elif path.suffix == ".mp4":
            display(Video(str(path), embed=True))
        else:
            display(Image(filename=str(path)))
    print(f"{what}: {path}")


def animation_of(run_directory: str | Path) -> Path:
    """The animation a run wrote into ``run_directory`` (``animation.mp4`` when matplotlib found ffmpeg,
    else ``animation.gif``; the gif's name if neither exists, for :func:`show_file` to say so)."""
    directory = Path(run_directory)
    for name in ANIMATION_NAMES:
        if (directory / name).exists():
            return directory / name
    return directory / "animation.gif"


def show_animation(run_directory: str | Path, what: str = "animation") -> None:
    """:func:`show_file` of the run's animation."""
    show_file(animation_of(run_directory), what)
