"""The live 3-D view of a cell in the browser (viser): scene and side panel."""

from shared.viewer.panel import StatusPanel
from shared.viewer.presenter import CellPresenter
from shared.viewer.scene import ARM_RGB, CellView, ObjectShape

__all__ = ["ARM_RGB", "CellPresenter", "CellView", "ObjectShape", "StatusPanel"]
