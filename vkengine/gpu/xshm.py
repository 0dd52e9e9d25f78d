"""Putting frames into an X window through MIT-SHM shared memory (libxcb, libxcb-shm).

Mesa's Vulkan WSI on a software device (lavapipe) uses shared memory only where the X
server also has DRI3. Xvfb, Xvnc and other virtual servers have MIT-SHM but no DRI3, so
there every ``vkQueuePresentKHR`` writes the whole frame into the X socket (at 1900x900,
6.8 MB a frame: about 4 ms here, with Xvfb's read of it). OpenGL's software path
(llvmpipe's XShmPutImage) sends a 40-byte request instead, the pixels staying in memory
both processes map. ``XShm`` does the same for the engine: frames are rendered straight
into System V shared-memory segments attached to the server, and ``put`` asks the server
to copy one into the window.

A connection of its own (not GLFW's Xlib one), so the present thread may use it freely.
Every failure while setting up raises ``XShmUnavailable`` with the reason, and the caller
presents through the WSI instead: no MIT-SHM, a server on another machine (the attach is
refused), a private IPC namespace, a window whose pixels are neither 32-bit BGRX nor
16-bit RGB 5-6-5.
"""

from __future__ import annotations

import os
from typing import TYPE_CHECKING

import cffi

if TYPE_CHECKING:  # not at run time: the X connection needs no Vulkan binding
    from .vk import CData

_CDEF = """
typedef struct xcb_connection_t xcb_connection_t;
typedef struct { unsigned int sequence; } xcb_void_cookie_t;
typedef struct { unsigned int sequence; } xcb_cookie_t;
typedef struct {
    uint8_t response_type; uint8_t error_code; uint16_t sequence; uint32_t resource_id;
    uint16_t minor_code; uint8_t major_code; uint8_t pad0; uint32_t pad[5];
    uint32_t full_sequence;
} xcb_generic_error_t;
typedef struct {
    uint8_t status; uint8_t pad0; uint16_t protocol_major_version;
    uint16_t protocol_minor_version; uint16_t length; uint32_t release_number;
    uint32_t resource_id_base; uint32_t resource_id_mask; uint32_t motion_buffer_size;
    uint16_t vendor_len; uint16_t maximum_request_length; uint8_t roots_len;
    uint8_t pixmap_formats_len; uint8_t image_byte_order; uint8_t bitmap_format_bit_order;
    uint8_t bitmap_format_scanline_unit; uint8_t bitmap_format_scanline_pad;
    uint8_t min_keycode; uint8_t max_keycode; uint8_t pad1[4];
} xcb_setup_t;
typedef struct {
    uint8_t depth; uint8_t bits_per_pixel; uint8_t scanline_pad; uint8_t pad0[5];
} xcb_format_t;
typedef struct {
    uint8_t response_type; uint8_t pad0; uint16_t sequence; uint32_t length;
    uint8_t present; uint8_t major_opcode; uint8_t first_event; uint8_t first_error;
} xcb_query_extension_reply_t;
typedef struct {
    uint8_t response_type; uint8_t depth; uint16_t sequence; uint32_t length;
    uint32_t root; int16_t x; int16_t y; uint16_t width; uint16_t height;
    uint16_t border_width; uint8_t pad0[2];
} xcb_get_geometry_reply_t;
typedef struct {
    uint8_t response_type; uint8_t shared_pixmaps; uint16_t sequence; uint32_t length;
    uint16_t major_version; uint16_t minor_version; uint16_t uid; uint16_t gid;
    uint8_t pixmap_format; uint8_t pad0[15];
} xcb_shm_query_version_reply_t;

xcb_connection_t *xcb_connect(const char *displayname, int *screenp);
int xcb_connection_has_error(xcb_connection_t *c);
void xcb_disconnect(xcb_connection_t *c);
int xcb_flush(xcb_connection_t *c);
uint32_t xcb_generate_id(xcb_connection_t *c);
const xcb_setup_t *xcb_get_setup(xcb_connection_t *c);
xcb_format_t *xcb_setup_pixmap_formats(const xcb_setup_t *R);
xcb_generic_error_t *xcb_request_check(xcb_connection_t *c, xcb_void_cookie_t cookie);
void *xcb_poll_for_event(xcb_connection_t *c);
xcb_cookie_t xcb_query_extension(xcb_connection_t *c, uint16_t name_len, const char *name);
xcb_query_extension_reply_t *xcb_query_extension_reply(xcb_connection_t *c,
    xcb_cookie_t cookie, xcb_generic_error_t **e);
xcb_cookie_t xcb_get_geometry(xcb_connection_t *c, uint32_t drawable);
xcb_get_geometry_reply_t *xcb_get_geometry_reply(xcb_connection_t *c, xcb_cookie_t cookie,
    xcb_generic_error_t **e);
xcb_void_cookie_t xcb_create_gc_checked(xcb_connection_t *c, uint32_t cid, uint32_t drawable,
    uint32_t value_mask, const void *value_list);
xcb_void_cookie_t xcb_free_gc(xcb_connection_t *c, uint32_t gc);
xcb_cookie_t xcb_get_input_focus(xcb_connection_t *c);
void *xcb_get_input_focus_reply(xcb_connection_t *c, xcb_cookie_t cookie,
    xcb_generic_error_t **e);

xcb_cookie_t xcb_shm_query_version(xcb_connection_t *c);
xcb_shm_query_version_reply_t *xcb_shm_query_version_reply(xcb_connection_t *c,
    xcb_cookie_t cookie, xcb_generic_error_t **e);
xcb_void_cookie_t xcb_shm_attach_checked(xcb_connection_t *c, uint32_t shmseg,
    uint32_t shmid, uint8_t read_only);
xcb_void_cookie_t xcb_shm_detach(xcb_connection_t *c, uint32_t shmseg);
xcb_void_cookie_t xcb_shm_put_image_checked(xcb_connection_t *c, uint32_t drawable,
    uint32_t gc, uint16_t total_width, uint16_t total_height, uint16_t src_x, uint16_t src_y,
    uint16_t src_width, uint16_t src_height, int16_t dst_x, int16_t dst_y, uint8_t depth,
    uint8_t format, uint8_t send_event, uint32_t shmseg, uint32_t offset);

int shmget(int key, size_t size, int shmflg);
void *shmat(int shmid, const void *shmaddr, int shmflg);
int shmdt(const void *shmaddr);
int shmctl(int shmid, int cmd, void *buf);
void free(void *ptr);
"""

_ffi = cffi.FFI()
_ffi.cdef(_CDEF)
_IPC_PRIVATE, _IPC_CREAT, _IPC_RMID = 0, 0o1000, 0
_Z_PIXMAP = 2
_LSB_FIRST = 0
# (depth, bits per pixel) of the windows whose pixels frames can be put in: 0x00RRGGBB in
# 32-bit words, and 16-bit RRRRRGGGGGGBBBBB (every X server's depth 16 is 5-6-5; 15 is
# 5-5-5), both little-endian (checked in _check_server).
PIXEL_LAYOUTS = ((24, 32), (16, 16))
#: libxcb, libxcb-shm and the C library, loaded on first use.
_libs: tuple[CData, CData, CData] | None = None


class XShmUnavailable(Exception):
    """Why frames cannot go through shared memory here (one line)."""


class XShmError(Exception):
    """An X error while presenting; ``code`` is the X error code."""

    def __init__(self, code: int, what: str) -> None:
        super().__init__(f"X error {code} from {what}")
        self.code = code


def _load() -> tuple[CData, CData, CData]:
    global _libs
    if _libs is None:
        try:
            _libs = (_ffi.dlopen("libxcb.so.1"), _ffi.dlopen("libxcb-shm.so.0"),
                     _ffi.dlopen(None))
        except OSError as exc:
            raise XShmUnavailable(f"libxcb-shm cannot be loaded ({exc})") from None
    return _libs


class Segment:
    """One shared-memory segment of ``size`` bytes, mapped here and attached to the
    server; ``address`` is the int address of its first byte."""

    def __init__(self, shm: XShm, size: int) -> None:
        xcb, xshm, libc = _load()
        self.shm = shm
        self.seg = 0
        self._ptr = None
        shmid = libc.shmget(_IPC_PRIVATE, size, _IPC_CREAT | 0o600)
        if shmid < 0:
            raise XShmUnavailable(f"shmget of {size} bytes failed "
                                  f"({os.strerror(_ffi.errno)})")
        self._ptr = libc.shmat(shmid, _ffi.NULL, 0)
        try:
            if int(_ffi.cast("intptr_t", self._ptr)) == -1:
                self._ptr = None
                raise XShmUnavailable(f"shmat failed ({os.strerror(_ffi.errno)})")
            seg = xcb.xcb_generate_id(shm.conn)
            try:
                shm.checked(xshm.xcb_shm_attach_checked(shm.conn, seg, shmid, 1), "ShmAttach")
            except XShmError as exc:
                raise XShmUnavailable(f"the X server cannot attach this process's shared "
                                      f"memory (X error {exc.code}: it runs on another "
                                      "machine or in another IPC namespace)") from None
            self.seg = seg
        except BaseException:
            self.close()
            raise
        finally:
            # Freed by the kernel once both sides detach, even if this process is killed.
            libc.shmctl(shmid, _IPC_RMID, _ffi.NULL)
        self.address = int(_ffi.cast("uintptr_t", self._ptr))

    def close(self) -> None:
        """Detach from the server and unmap (after everything that writes into it is gone)."""
        xcb, xshm, libc = _load()
        if self.seg and self.shm.conn is not None:
            xshm.xcb_shm_detach(self.shm.conn, self.seg)
            xcb.xcb_flush(self.shm.conn)
            self.seg = 0
        if self._ptr is not None:
            libc.shmdt(self._ptr)
            self._ptr = None


class XShm:
    """A connection to the X server that puts shared-memory images into ``window``."""

    def __init__(self, window: int) -> None:
        xcb, _, _ = _load()
        self.window = int(window)
        self.gc = 0
        self.conn = xcb.xcb_connect(_ffi.NULL, _ffi.NULL)   # $DISPLAY, as GLFW
        try:
            if xcb.xcb_connection_has_error(self.conn):
                raise XShmUnavailable("cannot connect to the X display")
            self._check_server()
            self.depth = self._window_depth()
            self.gc = xcb.xcb_generate_id(self.conn)
            self.checked(xcb.xcb_create_gc_checked(self.conn, self.gc, self.window, 0,
                                                    _ffi.NULL), "CreateGC")
        except XShmError as exc:
            self.close()
            raise XShmUnavailable(str(exc)) from None
        except BaseException:
            self.close()
            raise

    def _reply(self, reply: CData) -> CData:
        if reply == _ffi.NULL:
            return None
        return _ffi.gc(reply, _load()[2].free)

    def has_extension(self, name: str) -> bool:
        xcb = _load()[0]
        raw = name.encode()
        reply = self._reply(xcb.xcb_query_extension_reply(
            self.conn, xcb.xcb_query_extension(self.conn, len(raw), raw), _ffi.NULL))
        return reply is not None and bool(reply.present)

    def _check_server(self) -> None:
        xcb, xshm, _ = _load()
        if not self.has_extension("MIT-SHM"):
            raise XShmUnavailable("the X server has no MIT-SHM extension")
        version = self._reply(xshm.xcb_shm_query_version_reply(
            self.conn, xshm.xcb_shm_query_version(self.conn), _ffi.NULL))
        if version is None:
            raise XShmUnavailable("the X server's MIT-SHM does not answer")
        setup = xcb.xcb_get_setup(self.conn)
        if setup.image_byte_order != _LSB_FIRST:
            raise XShmUnavailable("the X server's images are big-endian")
        formats = xcb.xcb_setup_pixmap_formats(setup)
        self.bits = {formats[i].depth: formats[i].bits_per_pixel
                     for i in range(setup.pixmap_formats_len)}

    def _window_depth(self) -> int:
        xcb = _load()[0]
        geometry = self._reply(xcb.xcb_get_geometry_reply(
            self.conn, xcb.xcb_get_geometry(self.conn, self.window), _ffi.NULL))
        if geometry is None:
            raise XShmUnavailable("the window is not on this X server")
        depth = int(geometry.depth)
        if (depth, self.bits.get(depth)) not in PIXEL_LAYOUTS:
            raise XShmUnavailable(f"the window's pixels are {depth}-bit in "
                                  f"{self.bits.get(depth)}-bit words, not 24 in 32 or "
                                  "16 in 16")
        self.bits_per_pixel = self.bits[depth]
        return depth

    def checked(self, cookie: CData, what: str) -> None:
        """Wait for the request of ``cookie``; ``XShmError`` if the server refused it."""
        xcb, _, libc = _load()
        error = xcb.xcb_request_check(self.conn, cookie)
        if error != _ffi.NULL:
            code = int(error.error_code)
            libc.free(error)
            raise XShmError(code, what)
        if xcb.xcb_connection_has_error(self.conn):
            raise XShmError(0, f"{what} (the connection to the X display is lost)")

    def segment(self, size: int) -> Segment:
        return Segment(self, size)

    def put(self, segment: Segment, offset: int, stride_px: int, width: int,
            height: int) -> tuple[CData, CData]:
        """Ask the server to copy ``width`` x ``height`` pixels (rows ``stride_px`` apart,
        from byte ``offset``) of ``segment`` into the window's top-left corner; returns
        what ``wait`` takes. The requests are sent, not waited for: the put, and a request
        with a reply, whose reply says the put is done."""
        xcb, xshm, _ = _load()
        put = xshm.xcb_shm_put_image_checked(
            self.conn, self.window, self.gc, stride_px, height, 0, 0, width, height, 0, 0,
            self.depth, _Z_PIXMAP, 0, segment.seg, offset)
        done = xcb.xcb_get_input_focus(self.conn)
        xcb.xcb_flush(self.conn)
        return put, done

    def wait(self, cookies: tuple[CData, CData]) -> None:
        """Return once the server has done the ``put`` of ``cookies`` (the segment may be
        written again); ``XShmError`` if it failed (the window destroyed, say)."""
        xcb, _, libc = _load()
        put, done = cookies
        self._reply(xcb.xcb_get_input_focus_reply(self.conn, done, _ffi.NULL))
        self.checked(put, "ShmPutImage")   # answered at once: a later reply has come
        while (event := xcb.xcb_poll_for_event(self.conn)) != _ffi.NULL:
            libc.free(event)   # none are asked for; this keeps the queue empty

    def close(self) -> None:
        xcb, _, _ = _load()
        if self.conn is None:
            return
        if self.gc and not xcb.xcb_connection_has_error(self.conn):
            xcb.xcb_free_gc(self.conn, self.gc)
            xcb.xcb_flush(self.conn)
        xcb.xcb_disconnect(self.conn)
        self.conn = None


__all__ = ["PIXEL_LAYOUTS", "Segment", "XShm", "XShmError", "XShmUnavailable"]
