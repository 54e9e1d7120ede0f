"""The live view: a page in the browser that shows and steers a running system.

``neurosim view FILE`` builds the system exactly as ``neurosim run`` does and serves the page
(:mod:`.server`, starlette on uvicorn) while the simulation runs in a thread of its own
(:mod:`.live`), stepped between commands; ``neurosim view TRACE.h5`` replays a trace
(:mod:`.replay`). The protocol between the page (``static/``) and the server is
``neurosim/view/PROTOCOL.md``. Needs the ``view`` extra (starlette, uvicorn, websockets).
"""

from .command import add_parser, cmd_view

__all__ = ["add_parser", "cmd_view"]
