"""EGL devices and the current EGL display, through ctypes: which GPU (or software device) a headless
context runs on.

glcontext's EGL backend makes its display on device ``GLCONTEXT_DEVICE_INDEX``
(0 unless set) of ``eglQueryDevicesEXT``'s list. glvnd builds that list from
the vendor files it finds (NVIDIA's ``10_nvidia.json``, Mesa's
``50_mesa.json``), so where NVIDIA's file is missing the list holds only
Mesa's software device and everything renders on llvmpipe: the bench
records the device and the EGL vendor next to the GL renderer string.
"""

from __future__ import annotations

import ctypes
import ctypes.util
import functools
from dataclasses import asdict, dataclass

EGL_VENDOR = 0x3053
EGL_VERSION = 0x3054
EGL_EXTENSIONS = 0x3055
EGL_DEVICE_EXT = 0x322C
EGL_DRM_DEVICE_FILE_EXT = 0x3233
EGL_RENDERER_EXT = 0x335F  # EGL_EXT_device_query_name

_vp = ctypes.c_void_p


@dataclass(frozen=True)
class Device:
    index: int
    extensions: tuple[str, ...]
    drm_file: str | None = None
    name: str | None = None  # the device's renderer name, where EGL_EXT_device_query_name gives one

    @property
    def software(self) -> bool:
        return "EGL_MESA_device_software" in self.extensions

    @property
    def nvidia(self) -> bool:
        return "EGL_NV_device_cuda" in self.extensions

    def describe(self) -> str:
        what = self.name or ("NVIDIA" if self.nvidia else "software (Mesa)" if self.software else "unnamed")
        return f"{self.index}: {what}" + (f" ({self.drm_file})" if self.drm_file else "")

    def as_dict(self) -> dict:
        d = asdict(self)
        d["extensions"] = list(self.extensions)
        d["software"] = self.software
        return d


class _Egl:
    def __init__(self, lib: ctypes.CDLL):
        self.lib = lib
        lib.eglGetProcAddress.restype = _vp
        lib.eglGetProcAddress.argtypes = [ctypes.c_char_p]
        lib.eglGetCurrentDisplay.restype = _vp
        lib.eglGetCurrentDisplay.argtypes = []
        lib.eglQueryString.restype = ctypes.c_char_p
        lib.eglQueryString.argtypes = [_vp, ctypes.c_int]
        # extension functions come only through eglGetProcAddress
        self.query_devices = self._proc("eglQueryDevicesEXT", ctypes.c_uint, ctypes.c_int, ctypes.POINTER(_vp),
                                        ctypes.POINTER(ctypes.c_int))
        self.device_string = self._proc("eglQueryDeviceStringEXT", ctypes.c_char_p, _vp, ctypes.c_int)
        self.display_attrib = self._proc("eglQueryDisplayAttribEXT", ctypes.c_uint, _vp, ctypes.c_int,
                                         ctypes.POINTER(ctypes.c_ssize_t))

    def _proc(self, name: str, restype, *argtypes):
        p = self.lib.eglGetProcAddress(name.encode())
        return ctypes.CFUNCTYPE(restype, *argtypes)(p) if p else None

    def handles(self) -> list[int] | None:
        if self.query_devices is None:
            return None
        n = ctypes.c_int(0)
        if not self.query_devices(0, None, ctypes.byref(n)):
            return None
        arr = (_vp * max(n.value, 1))()
        if not self.query_devices(n.value, arr, ctypes.byref(n)):
            return None
        return [arr[i] for i in range(n.value)]

    def device(self, index: int, handle) -> Device:
        def string(what):
            s = self.device_string(handle, what) if self.device_string else None
            return s.decode(errors="replace") if s else None

        exts = tuple((string(EGL_EXTENSIONS) or "").split())
        # strings a device lacks are asked only where its extensions offer them (else EGL_BAD_PARAMETER)
        drm = string(EGL_DRM_DEVICE_FILE_EXT) if "EGL_EXT_device_drm" in exts else None
        name = string(EGL_RENDERER_EXT) if "EGL_EXT_device_query_name" in exts else None
        return Device(index, exts, drm, name)


@functools.lru_cache(maxsize=1)
def _load() -> _Egl | None:
    for name in ("libEGL.so.1", ctypes.util.find_library("EGL")):
        if not name:
            continue
        try:
            return _Egl(ctypes.CDLL(name))
        except (OSError, AttributeError):
            continue
    return None


def devices() -> list[Device] | None:
    """The EGL devices in glcontext's order; None where EGL or its device enumeration is missing."""
    egl = _load()
    handles = egl.handles() if egl else None
    if handles is None:
        return None
    return [egl.device(i, h) for i, h in enumerate(handles)]


def current() -> dict | None:
    """The current EGL display's vendor and version and the device it runs on; None without a current one."""
    egl = _load()
    if egl is None:
        return None
    dpy = egl.lib.eglGetCurrentDisplay()
    if not dpy:
        return None

    def q(what):
        s = egl.lib.eglQueryString(dpy, what)
        return s.decode(errors="replace") if s else None

    out = {"vendor": q(EGL_VENDOR), "version": q(EGL_VERSION), "device_index": None, "device": None, "devices": None}
    handles = egl.handles()
    if handles is not None:
        out["devices"] = [egl.device(i, h).describe() for i, h in enumerate(handles)]
        attrib = ctypes.c_ssize_t(0)
        if egl.display_attrib is not None and egl.display_attrib(dpy, EGL_DEVICE_EXT, ctypes.byref(attrib)):
            for i, h in enumerate(handles):
                if h == attrib.value:
                    out["device_index"] = i
                    out["device"] = egl.device(i, h).as_dict()
    return out
