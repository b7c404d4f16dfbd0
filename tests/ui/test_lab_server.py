"""mm5 lab's HTTP API and assets, without a browser (urllib against a live
server on a free port)."""

from __future__ import annotations

import json
import re
import urllib.error
import urllib.request
from importlib import resources

import pytest

from emu.ui.server import STATIC_FILES, TOKEN_HEADER, page_url, url_of
from emu.ui.session import Session


def get(url):
    with urllib.request.urlopen(url, timeout=10) as response:
        return response.status, response.headers["Content-Type"], response.read()


def api_get(server, path, headers=None):
    """GET an API path with the run's token, as the page does."""
    request = urllib.request.Request(url_of(server) + path,
                                     headers={TOKEN_HEADER: server.lab.token, **(headers or {})})
    with urllib.request.urlopen(request, timeout=10) as response:
        return response.status, response.headers["Content-Type"], response.read()


def post(server, body, headers=None):
    request = urllib.request.Request(url_of(server) + "api/command", json.dumps(body).encode(),
                                     {"Content-Type": "application/json",
                                      TOKEN_HEADER: server.lab.token, **(headers or {})})
    try:
        with urllib.request.urlopen(request, timeout=30) as response:
            return response.status, json.loads(response.read())
    except urllib.error.HTTPError as exc:
        return exc.code, json.loads(exc.read())


def test_assets_are_served_and_load_nothing_from_the_network(lab_server):
    url, server = lab_server(Session.for_step(50, [21, 3]))
    status, kind, page = get(url)
    assert status == 200 and kind.startswith("text/html")
    for name in STATIC_FILES:
        status, _, data = get(url + "static/" + name)
        assert status == 200 and data == (resources.files("emu.ui") / "static" / name).read_bytes()
        text = data.decode()
        # the only absolute URL allowed is the SVG namespace name (never fetched)
        urls = set(re.findall(r"(?:https?:)?//[\w.-]+\.\w+[^\s\"')]*", text))
        assert urls <= {"http://www.w3.org/2000/svg"}, (name, urls)
    with pytest.raises(urllib.error.HTTPError):
        get(url + "static/../session.py")


def test_state_listing_and_a_run_in_slices(lab_server):
    url, server = lab_server(Session.for_step(50, [21, 3]))
    state = json.loads(api_get(server, "api/state")[2])
    assert state["where"].startswith("7FE4H")           # the stub's CALL STEP
    unchanged = json.loads(api_get(server, f"api/state?since={state['version']}")[2])
    assert unchanged == {"version": state["version"], "unchanged": True}
    listing = json.loads(api_get(server, "api/listing")[2])
    [out] = [ln for ln in listing["lines"] if ln["code"] and "OUT     (C),D" in ln["source"]]
    status, snap = post(server, {"op": "toggle", "line": out["index"]})
    assert status == 200 and snap["breakpoints"] == [out["address"]]
    slices = 0
    while True:
        status, snap = post(server, {"op": "run", "budget": 500})
        slices += 1
        if snap["stop"]["reason"] != "budget":
            break
    assert snap["stop"]["reason"] == "breakpoint" and snap["line"] == out["index"]
    assert snap["stop"]["tstates"] == 2207 and slices == 5   # 2207 T in slices of 500


def test_bad_requests_are_one_line_errors(lab_server):
    url, server = lab_server(Session.for_step(50, [21, 3]))
    assert post(server, {"op": "fly"}) == (400, {"error": "unknown command 'fly'"})
    status, body = post(server, {"op": "break", "address": "NOWHERE"})
    assert status == 400 and "NOWHERE" in body["error"]
    status, body = post(server, {"op": "load", "kind": "source", "text": " LD A,\n"})
    assert status == 400 and "<lab>:1" in body["error"]
    status, body = post(server, {"op": "load", "kind": "basic"})
    assert status == 400 and "issue 12" in body["error"]
    request = urllib.request.Request(url + "api/command", b"[not json",
                                     {"Content-Type": "application/json",
                                      TOKEN_HEADER: server.lab.token})
    with pytest.raises(urllib.error.HTTPError) as info:
        urllib.request.urlopen(request, timeout=10)
    assert info.value.code == 400
    # another site's page can only send a "simple" request: no JSON type, or another Host
    for headers in ({"Content-Type": "text/plain"},
                    {"Content-Type": "application/json", "Host": "evil.example:80"}):
        request = urllib.request.Request(url + "api/command", b'{"op": "step"}',
                                         {TOKEN_HEADER: server.lab.token, **headers})
        with pytest.raises(urllib.error.HTTPError) as info:
            urllib.request.urlopen(request, timeout=10)
        assert info.value.code == 403


def test_load_a_new_step_and_a_source(lab_server):
    url, server = lab_server(Session.for_step(50, [21, 3]))
    status, snap = post(server, {"op": "load", "kind": "step", "delay": "20", "joints": "0,100"})
    assert status == 200 and snap["listing_changed"] and snap["program"]["title"] == "@STEP 20,0,100"
    assert snap["step_call"]["cont"] > 0 and snap["step_call"]["del"][:2] == [0, 100]
    status, snap = post(server, {"op": "load", "kind": "source",
                              "text": " ORG 5000H\n LD A,1\n HALT\n END\n"})
    assert status == 200 and snap["pc"] == 0x5000
    status, snap = post(server, {"op": "run"})
    assert snap["stop"]["reason"] == "halt" and snap["registers"]["AF"] >> 8 == 1


def test_step_over_out_and_run_to_a_label(lab_server):
    url, server = lab_server(Session.for_step(50, [21, 3]))
    status, snap = post(server, {"op": "step"})
    assert snap["where"].startswith("7F00H STEP") and snap["changed"] == ["SP", "PC", "WZ"]
    status, snap = post(server, {"op": "run_to", "address": "ST5"})
    assert snap["stop"]["reason"] == "reached" and snap["where"].startswith(f"{snap['pc']:04X}H ST5")
    status, snap = post(server, {"op": "out"})
    assert snap["stop"]["reason"] == "return" and snap["arm"]["positions"][:2] == [21, 3]
    status, snap = post(server, {"op": "reset"})
    status, snap = post(server, {"op": "over"})
    assert snap["stop"]["reason"] == "step" and snap["arm"]["positions"][:2] == [21, 3]


# -- the run's token, Origin and INCLUDE confined (issue 24, fuzzing item 4) --

def _status(request):
    try:
        with urllib.request.urlopen(request, timeout=10) as response:
            return response.status, json.loads(response.read())
    except urllib.error.HTTPError as exc:
        return exc.code, json.loads(exc.read())


@pytest.mark.parametrize("path", ["api/state", "api/listing"])
def test_every_api_read_needs_the_token(lab_server, path):
    url, server = lab_server(Session.for_step(50, [21, 3]))
    token = server.lab.token
    assert len(token) >= 24
    for headers in ({}, {TOKEN_HEADER: ""}, {TOKEN_HEADER: token[:-1]},
                    {TOKEN_HEADER: token + "x"}, {TOKEN_HEADER: token.upper()}):
        status, body = _status(urllib.request.Request(url + path, headers=headers))
        assert status == 403 and "token" in body["error"], headers
    assert _status(urllib.request.Request(url + path + "?token=wrong"))[0] == 403
    # the token in the query (the URL the command prints) or in the header
    assert _status(urllib.request.Request(url + path + "?token=" + token))[0] == 200
    assert api_get(server, path)[0] == 200
    assert page_url(server) == url + "?token=" + token


def test_every_command_needs_the_token(lab_server):
    url, server = lab_server(Session.for_step(50, [21, 3]))
    before = post(server, {"op": "reset"})[1]["pc"]
    for token in ("", "nope", server.lab.token[1:]):
        request = urllib.request.Request(url + "api/command", b'{"op": "step", "count": 5}',
                                         {"Content-Type": "application/json", TOKEN_HEADER: token})
        status, body = _status(request)
        assert status == 403 and "token" in body["error"]
    # nothing ran
    assert json.loads(api_get(server, "api/state")[2])["pc"] == before


def test_two_servers_have_different_tokens(lab_server):
    _, one = lab_server(Session.for_step(50, [21, 3]))
    _, two = lab_server(Session.for_step(50, [21, 3]))
    assert one.lab.token != two.lab.token


@pytest.mark.parametrize("origin, allowed", [
    (None, True), ("http://127.0.0.1:{port}", True), ("http://localhost:{port}", True),
    ("http://127.0.0.1:{other}", False), ("http://evil.example", False), ("null", False),
    ("https://127.0.0.1:{port}", False), ("http://127.0.0.1:{port}/", False),
    ("http://127.0.0.1:{port}.evil.example", False)])
def test_origin_is_checked_as_well_as_host(lab_server, origin, allowed):
    url, server = lab_server(Session.for_step(50, [21, 3]))
    port = server.server_address[1]
    headers = {} if origin is None else {"Origin": origin.format(port=port, other=port + 1)}
    status, body = post(server, {"op": "step"}, headers)
    assert (status == 200) == allowed, (origin, body)
    request = urllib.request.Request(url + "api/state",
                                     headers={TOKEN_HEADER: server.lab.token, **headers})
    assert (_status(request)[0] == 200) == allowed
    if not allowed:
        assert "origin" in body["error"]


def test_a_source_loaded_from_the_page_includes_only_from_the_programs_folder(lab_server, tmp_path):
    secret = tmp_path / "secret.txt"
    secret.write_text(" DB 'TOP SECRET'\n")
    folder = tmp_path / "lab"
    folder.mkdir()
    (folder / "defs.inc").write_text("VAL EQU 7\n")
    (folder / "sub").mkdir()
    (folder / "sub" / "more.inc").write_text("MORE EQU 8\n")
    os_link = folder / "link.inc"
    os_link.symlink_to(secret)
    from emu.ui.server import make_server  # noqa: F401 - the fixture builds it
    url, server = lab_server(Session.for_step(50, [21, 3]))
    server.lab.root = str(folder)
    for name in (str(secret), "../secret.txt", "link.inc", "/etc/passwd"):
        status, body = post(server, {"op": "load", "kind": "source",
                                     "text": f" INCLUDE {name}\n HALT\n END\n"})
        assert status == 400 and "outside the program's folder" in body["error"], name
        assert "TOP SECRET" not in body["error"]
    # a file in the folder, or below it, is fine
    status, snap = post(server, {"op": "load", "kind": "source",
                                 "text": " INCLUDE defs.inc\n INCLUDE sub/more.inc\n"
                                         " LD A,VAL+MORE\n HALT\n END\n"})
    assert status == 200, snap
    assert post(server, {"op": "run"})[1]["registers"]["AF"] >> 8 == 15
