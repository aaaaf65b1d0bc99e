"""The HTML report opens in headless Chromium and shows every image: the screenshot holds
exactly as many pixels of each image's colours as the page displays (the images are
shown at an integer zoom, pixelated), so a broken or missing image would be counted out."""

from __future__ import annotations

import numpy as np

from .chromium import executable, screenshot
from .conftest import read_png

GREEN, BLUE, RED = (0, 200, 0), (0, 0, 255), (255, 0, 0)


def test_the_report_shows_every_image_in_chromium(downstream, key, tmp_path):
    browser = executable()
    downstream.write(
        test_colours=f"""
        import numpy as np

        def test_colours(image_baseline):
            image = np.zeros((32, 32, 3), np.uint8)
            image[:] = {GREEN}
            image[8:16, 8:16] = {BLUE}
            image_baseline(image)
    """
    )
    baseline = np.zeros((32, 32, 3), np.uint8)
    baseline[:] = GREEN
    downstream.baseline(key, "test_colours", "test_colours", baseline)
    downstream.run("--shaderlab-report", "report").assert_outcomes(failed=1)
    page = downstream.path / "report" / "index.html"
    assert page.read_text().count("width='256' height='256'") == 3  # 32 px at ×8

    shot = read_png(screenshot(page, tmp_path / "report.png", size=(1000, 900), browser=browser))[..., :3]
    counts = {
        name: int((shot == colour).all(axis=2).sum())
        for name, colour in (("green", GREEN), ("blue", BLUE), ("red", RED), ("black", (0, 0, 0)))
    }
    print(f"screenshot {shot.shape[1]}×{shot.shape[0]}: {counts}")
    zoom = 8 * 8
    assert counts["green"] == (32 * 32 + 32 * 32 - 8 * 8) * zoom  # baseline and obtained
    assert counts["blue"] == 8 * 8 * zoom  # the block in the obtained image
    assert counts["red"] == 8 * 8 * zoom  # the block in the amplified difference
    assert counts["black"] >= (32 * 32 - 8 * 8) * zoom  # the rest of the difference
