"""Demonstration data: the dataset's column layout, its loader, and the synthetic generator."""

from shared.data.dataset import Anthropometrics, FileRecord, LoadOptions, LoadSummary, load_dataset, load_measurements, load_take
from shared.data.demonstration import Demonstration, resample
from shared.data.frames import WorldFromMotive, yup_to_zup, zup_to_yup
from shared.data.objects import BIMANUAL_OBJECTS, HandoverObject
from shared.data.synth import SynthConfig, SynthReport, write_synthetic_dataset

__all__ = [
    "BIMANUAL_OBJECTS", "Anthropometrics", "Demonstration", "FileRecord", "HandoverObject", "LoadOptions",
    "LoadSummary", "SynthConfig", "SynthReport", "WorldFromMotive", "load_dataset", "load_measurements", "load_take",
    "resample", "write_synthetic_dataset", "yup_to_zup", "zup_to_yup",
]
