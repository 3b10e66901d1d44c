"""A window for live display (glfw), reporting events for the kernel's player."""

from __future__ import annotations

from embr_kernel.core.errors import EmbrError
from embr_kernel.output.renderer import Event

_KEYS = {"1": "1", "2": "2", "3": "3", "SPACE": "space", "ESCAPE": "escape", "Q": "q"}


class Window:
    def __init__(self, size: tuple[int, int], title: str):
        import glfw

        if not glfw.init():
            raise EmbrError(
                "no display: cannot open a window (set DISPLAY, or run under Xvfb: "
                "xvfb-run embr view …); offscreen rendering needs none"
            )
        glfw.window_hint(glfw.CONTEXT_VERSION_MAJOR, 3)
        glfw.window_hint(glfw.CONTEXT_VERSION_MINOR, 3)
        glfw.window_hint(glfw.OPENGL_PROFILE, glfw.OPENGL_CORE_PROFILE)
        glfw.window_hint(glfw.OPENGL_FORWARD_COMPAT, True)
        self.handle = glfw.create_window(size[0], size[1], title, None, None)
        if not self.handle:
            glfw.terminate()
            raise EmbrError("cannot open an OpenGL 3.3 window on this display")
        glfw.make_context_current(self.handle)
        glfw.swap_interval(1)
        self.events: list[Event] = []
        self._drag = None
        names = {getattr(glfw, f"KEY_{k}"): v for k, v in _KEYS.items()}

        def key(window, code, scancode, action, mods):
            if action == glfw.PRESS and code in names:
                self.events.append(Event("key", key=names[code]))

        def resize(window, width, height):
            self.events.append(Event("resize", size=(width, height)))

        def button(window, which, action, mods):
            self._drag = glfw.get_cursor_pos(window) if action == glfw.PRESS and which == 0 else None

        def cursor(window, x, y):
            if self._drag is not None:
                self.events.append(Event("drag", dx=x - self._drag[0], dy=y - self._drag[1]))
                self._drag = (x, y)

        def scroll(window, dx, dy):
            self.events.append(Event("scroll", dy=dy))

        glfw.set_key_callback(self.handle, key)
        glfw.set_framebuffer_size_callback(self.handle, resize)
        glfw.set_mouse_button_callback(self.handle, button)
        glfw.set_cursor_pos_callback(self.handle, cursor)
        glfw.set_scroll_callback(self.handle, scroll)
        self._glfw = glfw

    def poll(self) -> list[Event]:
        self._glfw.poll_events()
        if self._glfw.window_should_close(self.handle):
            self.events.append(Event("close"))
        events, self.events = self.events, []
        return events

    def swap(self) -> None:
        self._glfw.swap_buffers(self.handle)

    def close(self) -> None:
        self._glfw.destroy_window(self.handle)
        self._glfw.terminate()
