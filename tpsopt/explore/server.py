"""The explorer's local web server: Bokeh's server (Tornado) on 127.0.0.1 only, every asset served
by itself (BokehJS from the installed package: no network), and a guard in front of it that
refuses any request whose Host or Origin is not the server's own (no use from another site in the
same browser, no DNS rebinding). It reads only the file it was given and writes only into its
output folder, under names of its own.
"""

from __future__ import annotations

import sys
from pathlib import Path
from urllib.parse import urlsplit

from tornado import httputil

from tpsopt.explore.evaluation import Evaluation, Source

LOOPBACK = "127.0.0.1"


class HostGuard(httputil.HTTPServerConnectionDelegate):
    """Tornado's request delegate in front of an application: a request whose ``Host`` header is
    not one of ``hosts`` (``127.0.0.1:PORT``, ``localhost:PORT``), or whose ``Origin`` (sent with
    every cross-site request and every WebSocket) names another host, gets 403 and reaches nothing.
    ``refused`` counts them."""

    def __init__(self, app, hosts):
        self.app, self.hosts, self.refused = app, set(hosts), 0

    def start_request(self, server_conn, request_conn):
        stream = getattr(request_conn, "stream", None)
        if stream is not None:  # small WebSocket messages go at once (Nagle's delay costs ~40 ms a change)
            stream.set_nodelay(True)
        return _Guarded(self, self.app.start_request(server_conn, request_conn), request_conn)

    def on_close(self, server_conn):
        self.app.on_close(server_conn)

    def allows(self, headers) -> bool:
        origin = headers.get("Origin")
        if origin is not None and (origin == "null" or urlsplit(origin).netloc.lower() not in self.hosts):
            return False
        return headers.get("Host", "").lower() in self.hosts


class _Guarded(httputil.HTTPMessageDelegate):
    def __init__(self, guard: HostGuard, inner, connection):
        self.guard, self.inner, self.connection, self.refused = guard, inner, connection, False

    def headers_received(self, start_line, headers):
        if self.guard.allows(headers):
            return self.inner.headers_received(start_line, headers)
        self.refused = True
        self.guard.refused += 1
        body = b"refused: this explorer serves only its own page (Host and Origin must be the server's own)\n"
        self.connection.write_headers(httputil.ResponseStartLine("HTTP/1.1", 403, "Forbidden"),
                                      httputil.HTTPHeaders({"Content-Type": "text/plain; charset=utf-8",
                                                            "Content-Length": str(len(body)),
                                                            "Connection": "close"}), body)
        self.connection.finish()
        return None

    def data_received(self, chunk):
        return None if self.refused else self.inner.data_received(chunk)

    def finish(self):
        if not self.refused:
            self.inner.finish()

    def on_connection_close(self):
        if not self.refused:
            self.inner.on_connection_close()


class Saver:
    """Writes the shown design into the output folder, ``DESIGN.yaml`` (the design file ``simulate``
    takes) and, for a problem, ``PROBLEM-starts.yaml``: the problem file with the shown values as
    its first given start (``starts.values``); names of its own, never one from the page."""

    def __init__(self, source: Source, out: Path):
        self.source, self.out = source, Path(out)

    def __call__(self, shown: Evaluation) -> list[Path]:
        import copy

        import yaml

        from tpsopt.files import safe_name, write_file_atomic

        self.out.mkdir(parents=True, exist_ok=True)
        name = safe_name(self.source.name)
        design_file = self.out / f"{name}-explored.yaml"
        shown.design.to_yaml(design_file)
        written = [design_file]
        if self.source.problem is not None:
            data = copy.deepcopy(self.source.data)
            starts = dict(data.get("starts") or {})
            starts["values"] = [dict(shown.values), *starts.get("values", [])]
            data["starts"] = starts
            problem_file = self.out / f"{name}-starts.yaml"
            text = (f"# {name}: the problem with the explorer's design as its first start\n"
                    + yaml.safe_dump(data, sort_keys=False))
            write_file_atomic(problem_file, lambda tmp: Path(tmp).write_text(text))
            written.append(problem_file)
        return written


def start_server(source: Source, out: Path, port: int = 0):
    """Start the explorer's server on ``127.0.0.1:port`` (0: a free port) on the current IOLoop.

    Returns
    -------
    (server, url, guard)
        Bokeh's ``BaseServer`` (stop it with ``server.stop()``), the page's URL and the
        :class:`HostGuard` (its ``refused`` count).
    """
    from bokeh.application import Application
    from bokeh.application.handlers.function import FunctionHandler
    from bokeh.server.server import BaseServer
    from bokeh.server.tornado import BokehTornado
    from bokeh.server.util import bind_sockets
    from bokeh.settings import settings
    from tornado.httpserver import HTTPServer
    from tornado.ioloop import IOLoop

    from tpsopt.explore.page import Explorer

    settings.resources.set_value("server")  # BokehJS from this server, whatever BOKEH_RESOURCES says
    saver = Saver(source, out)
    def page(doc):
        Explorer(doc, source, saver)

    sockets, port = bind_sockets(LOOPBACK, port)
    hosts = [f"{LOOPBACK}:{port}", f"localhost:{port}"]
    app = BokehTornado({"/": Application(FunctionHandler(page))}, extra_websocket_origins=hosts,
                       absolute_url=f"http://{LOOPBACK}:{port}")
    guard = HostGuard(app, hosts)
    http = HTTPServer(guard)
    http.add_sockets(sockets)
    server = BaseServer(IOLoop.current(), app, http)
    server.start()
    return server, f"http://{LOOPBACK}:{port}/", guard


def serve(source: Source, out: Path, port: int = 0, browser: bool = True) -> int:
    """Run the explorer until SIGINT or SIGTERM (exit 130 or 143, raised as ``Interrupted`` by
    ``tpsopt.control.checkpoint``): the URL on standard output, the browser opened unless
    ``browser`` is False."""
    from tornado.ioloop import IOLoop, PeriodicCallback

    from tpsopt.control import checkpoint, pending

    loop = IOLoop.current()
    server, url, _ = start_server(source, out, port)
    print(f"tpsopt explore: {source.name} at {url} (Ctrl-C stops; saves go to {out}/)", flush=True)
    if browser:
        import webbrowser

        loop.add_callback(webbrowser.open, url)

    def watch():  # the command line records signals; act on one here, between requests
        if pending():
            loop.stop()

    watcher = PeriodicCallback(watch, 100)
    watcher.start()
    try:
        loop.start()
    finally:
        watcher.stop()
        server.stop()
        sys.stdout.flush()
    checkpoint()
    return 0
