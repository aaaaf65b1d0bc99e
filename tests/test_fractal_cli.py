"""`shaderlab fractal`: GPU and reference write the same picture; bad input is an error
with a reason, not a traceback."""

import numpy as np
from PIL import Image

from shaderlab.cli.main import main


def test_fractal_on_both_backends(tmp_path, capsys):
    for backend in ("gpu", "reference"):
        assert (
            main(
                [
                    "fractal",
                    "julia",
                    "-o",
                    str(tmp_path / f"{backend}.png"),
                    "--size",
                    "96x72",
                    "--zoom",
                    "2",
                    "--center",
                    "0.1",
                    "-0.2",
                    "--iterations",
                    "128",
                    "--backend",
                    backend,
                ]
            )
            == 0
        )
    out = capsys.readouterr().out
    assert "96x72 julia at 0.1-0.2i, zoom 2, 128 iterations in float32" in out
    gpu, ref = (np.asarray(Image.open(tmp_path / f"{k}.png")).astype(int) for k in ("gpu", "reference"))
    assert gpu.shape == (72, 96, 4) and np.abs(gpu - ref).max() <= 1 and gpu[..., :3].std() > 10


def test_fractal_options_and_errors(tmp_path, capsys):
    assert (
        main(
            [
                "fractal",
                "mandelbrot",
                "-o",
                str(tmp_path / "m.png"),
                "--size",
                "64x48",
                "--bands",
                "--precision",
                "float64",
                "--backend",
                "reference",
            ]
        )
        == 0
    )
    assert "in float64" in capsys.readouterr().out
    assert main(["fractal", "mandelbrot", "-o", str(tmp_path / "x.png"), "--zoom", "0"]) == 2
    assert "FractalView.zoom must be a positive number" in capsys.readouterr().err
    assert not (tmp_path / "x.png").exists()
