"""``copterlab serve``: the local web app (calculator, search, mission) in a browser."""

import ipaddress
from pathlib import Path
from typing import Annotated

import typer

from copterlab.cli._app import app


def is_loopback(host: str) -> bool:
    """True for 127.0.0.0/8, ::1 and ``localhost``."""
    if host == "localhost":
        return True
    try:
        return ipaddress.ip_address(host).is_loopback
    except ValueError:
        return False


@app.command()
def serve(
    host: Annotated[str, typer.Option(
        "--host", help="Address to listen on. The default is loopback only; anything else "
                       "lets other machines use the server.")] = "127.0.0.1",
    port: Annotated[int, typer.Option("--port", help="TCP port (0: any free port).")] = 8000,
    catalog: Annotated[Path | None, typer.Option(
        "--catalog", help="Catalog the page opens with: a folder or workbook (called "
                          "'local' in the page), or thesis (default) or market.")] = None,
) -> None:
    """Start the local web app: one-build calculator, search with a Pareto plot, mission
    flight, JSON API (docs at /docs). Works offline."""
    from copterlab.cli._app import one_line
    from copterlab.errors import CopterlabError

    if not 0 <= port <= 65535:
        typer.echo(f"--port must be between 0 and 65535, got {port}", err=True)
        raise typer.Exit(2)
    try:
        from copterlab.web.service import CatalogStore

        CatalogStore(catalog).get(None)  # a bad --catalog fails here, before any import
    except CopterlabError as e:
        typer.echo(one_line(e), err=True)
        raise typer.Exit(2) from None
    try:
        import uvicorn

        from copterlab.web.app import create_app
    except ImportError as e:
        typer.echo(f"copterlab serve needs the web extra ({e.name} is missing): "
                   f"pip install 'copterlab[web]'", err=True)
        raise typer.Exit(2) from None
    web = create_app(catalog)
    if not is_loopback(host):
        typer.echo(f"warning: listening on {host}: other machines can reach this server "
                   f"(it has no login)", err=True)
    import socket

    try:
        family, kind, proto, _, address = socket.getaddrinfo(
            host, port, type=socket.SOCK_STREAM)[0]
        sock = socket.socket(family, kind, proto)
        sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        sock.bind(address)
    except OSError as e:
        typer.echo(f"cannot listen on {host}:{port}: {e.strerror or e}", err=True)
        raise typer.Exit(2) from None
    bound_host, bound_port = sock.getsockname()[:2]
    shown = f"[{bound_host}]" if ":" in bound_host else bound_host
    typer.echo(f"copterlab serve: http://{shown}:{bound_port}/  (API docs at /docs; "
               f"Ctrl-C stops)", err=False)
    import sys

    sys.stdout.flush()
    server = uvicorn.Server(uvicorn.Config(web, log_level="warning", timeout_graceful_shutdown=2))
    try:
        server.run(sockets=[sock])
    except KeyboardInterrupt:
        raise typer.Exit(130) from None
