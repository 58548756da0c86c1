"""Pieces of the web viewer that need no browser."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from shared.viewer.scene import quat_z_to


@pytest.mark.parametrize("direction", [(1, 0, 0), (0, 1, 0), (0, 0, 1), (0, 0, -1), (0.3, -0.4, 0.8), (-1, 2, -3)])
def test_quat_turns_z_onto_the_segment_direction(direction) -> None:
    d = np.array(direction, dtype=float)
    matrix = np.zeros(9)
    mujoco.mju_quat2Mat(matrix, quat_z_to(d))  # MuJoCo's quaternions are w, x, y, z too
    np.testing.assert_allclose(matrix.reshape(3, 3) @ [0, 0, 1], d / np.linalg.norm(d), atol=1e-12)


def test_presenter_draws_the_newest_messages_and_refuses_bad_sizes() -> None:
    """A real viser server in this process (no browser): the scene nodes move to the
    newest message of each kind, and an unusable object size is reported, not raised."""
    import viser

    from shared.contract import Event, HandsPlan, ReceiverHands
    from shared.viewer import CellPresenter, CellView, ObjectShape, StatusPanel
    from tests.conftest import free_port

    server = viser.ViserServer(host="127.0.0.1", port=free_port(), verbose=False)
    try:
        view = CellView(server)
        presenter = CellPresenter(view, StatusPanel(server))
        for x in (0.70, 0.75):
            presenter.take(ReceiverHands(left=(x, -0.1, 1.0), right=(x, 0.1, 1.0), height_m=1.9, stand=(1.0, 0.0)))
        presenter.take(HandsPlan(left=(0.4, -0.1, 1.0), right=(0.4, 0.1, 1.0), phase=(0.2, 0.7, 0.1),
                                 controller="baseline"))
        presenter.draw()
        assert view._palms["left"].position == pytest.approx((0.75, -0.1, 1.0))
        head = view._figure["head"].position
        assert head[2] == pytest.approx(0.935 * 1.9, abs=0.1) and head[0] > 0.75
        assert presenter.panel._phase["transfer"].value == 70.0
        assert "baseline" in presenter.panel._phase_text.content
        assert "sizes" in presenter.take(Event(kind="handover_start", detail={"depth_m": "deep"}))
        assert presenter.take(Event(kind="handover_start", detail={
            "shape": "cylinder", "depth_m": 0.3, "width_m": 0.3, "height_m": 0.2})) is None
        assert view._object_shape == ObjectShape("cylinder", (0.3, 0.3, 0.2))
    finally:
        server.stop()
