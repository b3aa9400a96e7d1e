"""Road surfaces: sampled profiles and maps, analytic roads, readers, MPD, spectra, synthesis.

Heights are positive up, in metres; ``xi`` is the longitudinal road coordinate (m), ``y``
lateral (m). Text road files are in mm. The contact engine needs only :class:`Road`
(``height``, ``check_covers``, ``extended``) and :func:`road_from_spec`.

Curated surfaces ship as package data (``contactsim/data/roads``, :func:`package_roads_dir`);
a ``roads/`` folder in the current directory is searched first (:func:`curated_dir`).

Modules import one way, bottom to top: ``_types`` (errors, :class:`RoadLike`); ``_mpd``,
``_spectra``, ``_presets``, ``_curated``, ``_writers``; ``_analysis``; ``_road``; the readers
(``_read_common``, ``_read_format``; one module per format: ``_read_captif``, ``_read_asc``,
``_read_npz_h5``, ``_read_table``; ``_read_registry`` with :func:`read_road`),
``_synthesis``, ``_figure``; ``_spec``, ``_library``.
"""

from ._analysis import SUMMARY_STAGES, road_summary
from ._curated import curated_dir, curated_names, find_curated, package_roads_dir
from ._figure import RoadFigureData, road_figure_data
from ._library import CURATED, build_library
from ._mpd import MPDResult, bin_resample, mpd, mpd_test_profile, remove_spikes, road_mpd
from ._presets import TEXTURE_PRESETS, illustrative_levels
from ._read_asc import read_asc
from ._read_captif import read_captif, read_captif_raw
from ._read_common import DATUMS, DEFAULT_MAX_GAP, apply_datum, file_kind, road_from_samples
from ._read_registry import read_road
from ._read_table import read_table
from ._road import AnalyticRoad, Road, cleat, flat, sinusoid, step
from ._spec import FILE_OPTIONS, SPEC_HELP, parse_length, road_from_spec
from ._spectra import (
    ISO8608_CLASSES,
    ISO8608_N0,
    MIN_BAND_BINS,
    TextureSpectrum,
    band_edges,
    iso8608_class,
    iso8608_fit,
    profile_psd,
    road_texture_spectrum,
    texture_level,
    texture_spectrum,
    third_octave_centres,
)
from ._strip import sample_strip
from ._synthesis import (
    band_psd,
    bands_from_wavelengths,
    calibrate_mpd,
    impose_skewness,
    iso8608_psd,
    iso8608_road,
    read_spectrum,
    road_from_texture_spectrum,
    skewness,
    synthesize_map,
    synthesize_profile,
    texture_road,
)
from ._types import RoadError, RoadLike, RoadWarning
from ._writers import save_road

#: Spec of the default road of the README's main job (a curated textured surface).
DEFAULT_ROAD = "sma-0-11"

#: The curated 2D map of a curated 1D surface: the road a regular contact grid reads for it
#: under the CLI's default grid, ``--grid converged`` (a 1D profile is laterally uniform
#: and drives the whole patch width coherently; docs/convergence/converged.md).
ROAD_MAPS = {"sma-0-11": "sma-0-11-map"}


def map_of(spec: str) -> str | None:
    """The curated 2D map of the curated surface ``spec`` (:data:`ROAD_MAPS`), or None when
    it has none (any other spec: a file, an analytic road, a map already)."""
    return ROAD_MAPS.get(str(spec).strip().lower())


__all__ = [
    "Road",
    "AnalyticRoad",
    "RoadError",
    "RoadWarning",
    "RoadLike",
    "DEFAULT_ROAD",
    "ROAD_MAPS",
    "map_of",
    "DEFAULT_MAX_GAP",
    "SPEC_HELP",
    "FILE_OPTIONS",
    "flat",
    "sinusoid",
    "step",
    "cleat",
    "road_from_spec",
    "sample_strip",
    "parse_length",
    "curated_names",
    "find_curated",
    "curated_dir",
    "package_roads_dir",
    "read_road",
    "file_kind",
    "read_table",
    "read_asc",
    "read_captif",
    "read_captif_raw",
    "road_from_samples",
    "apply_datum",
    "DATUMS",
    "save_road",
    "road_summary",
    "SUMMARY_STAGES",
    "RoadFigureData",
    "road_figure_data",
    "mpd",
    "road_mpd",
    "MPDResult",
    "bin_resample",
    "remove_spikes",
    "mpd_test_profile",
    "TextureSpectrum",
    "texture_spectrum",
    "road_texture_spectrum",
    "texture_level",
    "third_octave_centres",
    "band_edges",
    "MIN_BAND_BINS",
    "profile_psd",
    "iso8608_fit",
    "iso8608_class",
    "ISO8608_CLASSES",
    "ISO8608_N0",
    "band_psd",
    "synthesize_profile",
    "synthesize_map",
    "iso8608_psd",
    "iso8608_road",
    "impose_skewness",
    "skewness",
    "calibrate_mpd",
    "texture_road",
    "road_from_texture_spectrum",
    "bands_from_wavelengths",
    "read_spectrum",
    "TEXTURE_PRESETS",
    "CURATED",
    "build_library",
    "illustrative_levels",
]
