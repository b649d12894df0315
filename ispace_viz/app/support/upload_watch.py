"""Say at once when a browser starts sending an upload that is too large.

viser buffers an upload completely before ``on_upload`` fires (a 5 MB file took ~30 s here
with no sign of life). The transfer's first message already carries its size, so a handler
registered next to viser's own on that message can show the one-line refusal of
:func:`ispace_viz.app.support.gate.upload_size` straight away; the upload callback then refuses the
content too. Uses viser's message-handler registry (``register_handler``), which viser 1.1.1
exposes on its websocket server; without it the check still happens on arrival.
"""

from __future__ import annotations

import logging
from collections.abc import Callable
from typing import Any

from ispace_viz.app.support.gate import upload_size

log = logging.getLogger(__name__)


def watch_uploads(target: Any, upload_handle: Any, report: Callable[[str], None]) -> bool:
    """Report too-large uploads to ``upload_handle`` as soon as they start; False if unsupported.

    ``target``: a :class:`~ispace_viz.app.draw.target.Target`. A per-client session listens on its own
    client's connection (the handler goes away with it), a shared one on the server.
    """
    try:
        from viser._messages import FileTransferStartUpload

        ws = (target.server._websock_server if target.client is None
              else target.client._websock_connection)
        uuid = upload_handle._impl.uuid
    except (ImportError, AttributeError):
        log.info("viser has no upload-start hook here: oversized uploads are refused on arrival")
        return False

    def on_start(client_id: int, message: Any) -> None:
        if getattr(message, "source_component_uuid", None) != uuid:
            return
        verdict = upload_size(getattr(message, "filename", "upload"), getattr(message, "size_bytes", None))
        if verdict.refused:
            report(f"⚠ {verdict.note}")

    ws.register_handler(FileTransferStartUpload, on_start)
    return True
