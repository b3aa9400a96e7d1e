"""Built-in tyre models: the linear and loaded in-plane rings (:mod:`.ring`, returning a
``ModalBasis``) and the FElupe 3D tyre (:mod:`.fe3d`: builders, cache and the shipped files).

Resolving tyre specs (``builtin:NAME`` or a file) moved to :func:`contactsim.resolve_model`
(:mod:`contactsim._models`, above tyres/ and rolling/). ``resolve``, ``builtin_names`` and
``load_tyre_file`` still work here with a DeprecationWarning, through the one deprecated
upward shim :mod:`contactsim.tyres._deprecated`.
"""

from ._deprecated import forward as _forward

__all__: list[str] = []

#: deprecated name -> (replacement, getter on contactsim._models)
_DEPRECATED = {
    "resolve": ("contactsim.resolve_model", lambda m: m.resolve_model),
    "builtin_names": ("contactsim.builtin_names", lambda m: m.builtin_names),
    "load_tyre_file": ("contactsim._models.load_tyre_file", lambda m: m.load_tyre_file),
}


def __getattr__(name: str):
    return _forward(__name__, name, _DEPRECATED)
