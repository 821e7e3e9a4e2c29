"""pydem_edu/plot/notebook.py: a run's files shown inline in a notebook, by their path in a script."""

from __future__ import annotations


def test_a_run_file_is_shown_by_its_path_outside_a_notebook(tmp_path, capsys):
    from pydem_edu.plot.notebook import animation_of, in_notebook, show_animation, show_file

    assert not in_notebook()  # pytest is no Jupyter kernel
    (tmp_path / "animation.gif").write_bytes(b"GIF89a")
    assert animation_of(tmp_path) == tmp_path / "animation.gif"
    show_animation(tmp_path, "the flow")
    show_file(tmp_path / "missing.png", "a figure")
    out = capsys.readouterr().out
    assert f"the flow: {tmp_path / 'animation.gif'}" in out and "a figure: not written" in out
