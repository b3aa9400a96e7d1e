"""Road surfaces: sampled profiles and maps, analytic roads, readers, MPD, spectra, synthesis.

Heights are positive up, in metres; ``xi`` is the longitudinal road coordinate (m), ``y``
lateral (m). Text road files are in mm. The contact engine needs only :class:`Road`
(``height``, ``check_covers``, ``extended``) and :func:`road_from_spec`.
"""

from ._library import CURATED, TEXTURE_PRESETS, build_library, illustrative_levels
from ._mpd import MPDResult, bin_resample, mpd, mpd_test_profile, remove_spikes, road_mpd
from ._readers import (
    DEFAULT_MAX_GAP,
    read_asc,
    read_captif,
    read_captif_raw,
    read_road,
    read_table,
    road_from_samples,
    save_road,
)
from ._road import AnalyticRoad, Road, RoadError, RoadWarning, cleat, flat, sinusoid, step
from ._spec import SPEC_HELP, curated_names, find_curated, parse_length, road_from_spec
from ._spectra import (
    ISO8608_CLASSES,
    TextureSpectrum,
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

#: Spec of the default road of the README's main job (a curated textured surface).
DEFAULT_ROAD = "sma-0-11"

__all__ = [
    "Road",
    "AnalyticRoad",
    "RoadError",
    "RoadWarning",
    "DEFAULT_ROAD",
    "DEFAULT_MAX_GAP",
    "SPEC_HELP",
    "flat",
    "sinusoid",
    "step",
    "cleat",
    "road_from_spec",
    "sample_strip",
    "parse_length",
    "curated_names",
    "find_curated",
    "read_road",
    "read_table",
    "read_asc",
    "read_captif",
    "read_captif_raw",
    "road_from_samples",
    "save_road",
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
    "profile_psd",
    "iso8608_fit",
    "iso8608_class",
    "ISO8608_CLASSES",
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
