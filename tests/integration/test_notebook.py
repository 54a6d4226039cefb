"""gpu_shading.notebook and RenderResult's Jupyter display; demos/chapter.ipynb runs
headless (nbclient, on an ipykernel of this very interpreter) and shows its images.

The interactive view is exercised without a browser: its toggles are called (and its
widgets clicked) directly, the canvas is asked for a frame the way jupyter_rfb's
front end asks, and every image is compared with the headless render of the same
state.
"""

from __future__ import annotations

import base64
import io
import json
import re
import sys
import time
from pathlib import Path

import numpy as np
import pytest

import gpu_shading
from gpu_shading import notebook as nb
from gpu_shading import viewstate

ROOT = Path(__file__).resolve().parents[2]
SCENE = ROOT / "demos" / "scenes" / "spheres.toml"
NOTEBOOK = ROOT / "demos" / "chapter.ipynb"
SIZE = (64, 48)
#: The chapter notebook must run in well under a minute on 2 cores (measured ~20 s
#: on lavapipe, kernel start included).
NOTEBOOK_BUDGET_S = 90


def _png(data: bytes) -> np.ndarray:
    import imageio.v3 as iio

    return iio.imread(io.BytesIO(data), extension=".png")


def _html_images(text: str) -> list[np.ndarray]:
    found = re.findall(r"data:image/(png|gif);base64,([A-Za-z0-9+/=]+)", text)
    return [_png(base64.b64decode(d)) for kind, d in found if kind == "png"]


@pytest.fixture(scope="module")
def result():
    return gpu_shading.render(SCENE, size=SIZE, shading="gouraud")


# --------------------------------------------------------------- RenderResult display


def test_render_result_shows_its_image_and_caption(result):
    np.testing.assert_array_equal(_png(result._repr_png_()), result.image)
    html = result._repr_html_()
    (img,) = _html_images(html)
    np.testing.assert_array_equal(img, result.image)
    caption = result.caption()
    assert caption.startswith("compute \u00b7 gouraud \u00b7 ")  # backend "auto"
    assert re.search(r"\d+\.\d ms \u00b7 64x48$", caption), caption
    assert "gouraud" in html and "64x48" in html
    assert result.mode == "gouraud" and result.timings["wall"] > 0


def test_caption_without_mode_or_timings():
    from gpu_shading.frame import RenderResult

    bare = RenderResult(None, np.zeros((2, 3, 3), np.uint8), None, "custom")
    assert bare.caption() == "custom \u00b7 3x2"
    bare.timings.update(prepare=0.001, raster=0.002)
    assert bare.frame_time == pytest.approx(0.003)


# ------------------------------------------------------------------ comparison, row


def test_comparison_shows_both_images_and_the_difference(result):
    phong = gpu_shading.render(SCENE, size=SIZE, shading="phong", outputs="linear")
    gouraud = gpu_shading.render(SCENE, size=SIZE, shading="gouraud", outputs="linear")
    c = nb.compare(gouraud, phong)
    assert c.report.space == "linear8" and c.report.max_abs > 10  # modes differ
    a, b, d = _html_images(c._repr_html_())
    np.testing.assert_array_equal(a, gouraud.image)
    np.testing.assert_array_equal(b, phong.image)
    np.testing.assert_array_equal(d, c.difference)
    assert "max" in c.caption() and "PSNR" in c.caption()
    assert _png(c._repr_png_()).shape == (SIZE[1], 3 * SIZE[0] + 8, 3)
    same = nb.compare(gouraud, gouraud)
    assert same.report.max_abs == 0 and (same.difference[..., 2] != 96).any()


def test_comparison_of_image_only_results_uses_output_levels(result):
    from gpu_shading.frame import RenderResult

    # What a GPU backend's kept renderer returns for outputs=("image",).
    a = RenderResult(None, result.image, None, "compute")
    b = RenderResult(None, result.image // 2, None, "compute")
    c = nb.compare(a, b)
    assert c.report.space == "image" and c.report.max_abs > 0


def test_row_and_animation_display(result):
    row = nb.row(result, result.image, labels=["one", "two"])
    assert len(_html_images(row._repr_html_())) == 2
    frames = np.zeros((3, 8, 8, 3), np.uint8)
    frames[1] = 255
    anim = nb.animation(frames, caption="three frames")
    html = anim._repr_html_()
    assert "data:image/gif;base64," in html and "three frames" in html
    import imageio.v3 as iio

    back = iio.imread(anim.gif_bytes(), index=None, extension=".gif")
    assert back.shape[0] == 3


# ------------------------------------------------------------------ interactive view


def _headless(view: nb.View) -> np.ndarray:
    scene = viewstate.scene_for(view.state, view.base)
    return gpu_shading.Renderer(view.state.backend).render(scene).image


def test_view_toggles_change_the_image_as_a_headless_render():
    view = nb.View(SCENE, size=SIZE)
    first = view.image.copy()
    np.testing.assert_array_equal(first, _headless(view))
    seen = [first]
    for toggle in (
        lambda: view.set_shading("flat"),
        view.toggle_model,
        view.toggle_interpolation,
        lambda: view.shininess(-6),
        view.next_light,
        lambda: view.orbit(40, 10),
        lambda: view.zoom(-300),
    ):
        before = view.image.copy()
        toggle()
        np.testing.assert_array_equal(view.image, _headless(view))
        seen.append(view.image.copy())
        if toggle != view.toggle_interpolation:  # flat: interpolation is moot
            assert not np.array_equal(view.image, before), view.state
    assert view.state.shading == "flat" and view.state.light == 0
    assert "flat" in view.describe()
    with pytest.raises(ValueError, match="shading"):
        view.set_shading("wireframe")


def test_view_keeps_one_renderer_per_backend():
    view = nb.View(SCENE, size=SIZE)
    view.set_shading("gouraud")
    view.set_shading("phong")
    assert list(view.renderers) == ["compute"]  # backend "auto", with an adapter
    view.set_backend("reference")
    view.set_shading("flat")
    assert list(view.renderers) == ["compute", "reference"]


def test_widget_buttons_and_canvas_show_the_render():
    pytest.importorskip("jupyter_rfb", reason="the [notebook] extra is not installed")
    pytest.importorskip("rendercanvas.jupyter")
    view = nb.View(SCENE, size=SIZE)
    box = view.widget()
    assert box is not None and view.canvas is not None
    frame = view.frame()
    assert frame.shape == (SIZE[1], SIZE[0], 4)
    np.testing.assert_array_equal(frame[..., :3], view.image)
    W = view._widgets
    W["shading"].value = "flat"  # as a click on the toggle button would
    assert view.state.shading == "flat"
    np.testing.assert_array_equal(view.frame()[..., :3], _headless(view))
    W["model"].click()
    assert view.state.model == "blinn"
    # "all lights" is a value the dropdown shows (None would show a blank box).
    assert W["light"].value == nb.ALL_LIGHTS and W["light"].label == "all"
    W["light"].value = 1
    assert view.state.light == 1
    W["light"].value = nb.ALL_LIGHTS
    assert view.state.light is None
    view.next_light()
    assert W["light"].value == 0 and W["light"].label.startswith("0: ")
    np.testing.assert_array_equal(view.frame()[..., :3], _headless(view))
    # A toggle called in Python moves the widgets with it.
    view.set_shading("gouraud")
    assert W["shading"].value == "gouraud" and "gouraud" in W["status"].value
    # Dragging on the canvas orbits.
    down = {"event_type": "pointer_down", "x": 10, "y": 10, "button": 1}
    move = {"event_type": "pointer_move", "x": 30, "y": 10, "button": 0}
    for event in (down, move):
        view.canvas.submit_event({"buttons": (1,), "modifiers": (), **event})
    view.canvas._process_events()
    assert view.state.yaw_deg == pytest.approx(350.0)
    np.testing.assert_array_equal(view.frame()[..., :3], _headless(view))


def test_widget_unavailable_says_how_to_install(monkeypatch):
    monkeypatch.setitem(sys.modules, "rendercanvas.jupyter", None)
    with pytest.raises(nb.WidgetUnavailable, match=r"gpu-shading\[notebook\]"):
        nb.View(SCENE, size=SIZE).widget()


# ------------------------------------------------------------------ chapter notebook


def _venv_kernel(tmp_path: Path) -> str:
    """A kernelspec for this interpreter (the project's venv), found first on
    JUPYTER_PATH: nbclient must not pick up another python's ``python3`` kernel."""
    spec = tmp_path / "jupyter" / "kernels" / "gpu-shading-test"
    spec.mkdir(parents=True)
    argv = [sys.executable, "-m", "ipykernel_launcher", "-f", "{connection_file}"]
    kernel = {"argv": argv, "display_name": "gpu-shading (test)", "language": "python"}
    (spec / "kernel.json").write_text(json.dumps(kernel))
    return "gpu-shading-test"


def test_chapter_notebook_runs_headless_and_shows_images(tmp_path, monkeypatch):
    nbformat = pytest.importorskip("nbformat")
    nbclient = pytest.importorskip("nbclient")
    pytest.importorskip("ipykernel")
    monkeypatch.setenv("JUPYTER_PATH", str(tmp_path / "jupyter"))
    name = _venv_kernel(tmp_path)
    notebook = nbformat.read(NOTEBOOK, as_version=4)
    # The committed notebook carries no outputs (Jupyter or this test fill them in).
    assert all(not c.get("outputs") for c in notebook.cells if c.cell_type == "code")
    client = nbclient.NotebookClient(
        notebook,
        timeout=NOTEBOOK_BUDGET_S,
        kernel_name=name,
        resources={"metadata": {"path": str(tmp_path)}},
    )
    t0 = time.perf_counter()
    client.execute()  # raises CellExecutionError on any error in any cell
    elapsed = time.perf_counter() - t0
    outputs = [o for c in notebook.cells if c.cell_type == "code" for o in c.outputs]
    assert not [o for o in outputs if o.output_type == "error"]
    images = [o for o in outputs if "image/png" in o.get("data", {})]
    # Every section shows at least one image; ten figures in all.
    assert len(images) >= 10, len(images)
    for o in images:
        assert _png(base64.b64decode(o["data"]["image/png"])).size > 0
    gifs = [
        o for o in outputs if "data:image/gif" in o.get("data", {}).get("text/html", "")
    ]
    assert gifs, "the turntable animation shows"
    table = [o for o in outputs if "text/markdown" in o.get("data", {})]
    assert table and "| reference |" in table[0]["data"]["text/markdown"]
    assert elapsed < NOTEBOOK_BUDGET_S, elapsed
    print(f"chapter notebook executed in {elapsed:.1f} s")
