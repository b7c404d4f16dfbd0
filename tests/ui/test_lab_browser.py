"""mm5 lab in a real browser: headless Chromium (Debian's package) driven by
playwright, clicking through a session as a learner would.

Screenshots go to the test's tmp folder; with MM5_LAB_FIGURES=docs/figures
they are also written there (that is how the README's figures are made).
"""

from __future__ import annotations

import os
import shutil

import pytest

from emu.ui.server import page_url
from emu.ui.session import Session

# In a parallel run (pytest -n auto --dist loadgroup, the README's command) these
# share one worker, so one Chromium starts (the session-scoped `browser`), not
# one per worker.
pytestmark = pytest.mark.xdist_group("chromium")

OUT_LINE = "#listing .line.code:has-text('SEND IT OUT')"
STOP = "document.getElementById('stop-text').textContent"


def shot(page, tmp_path, name):
    path = tmp_path / name
    page.screenshot(path=str(path))
    folder = os.environ.get("MM5_LAB_FIGURES")
    if folder:
        shutil.copyfile(path, os.path.join(folder, name))
    return path


def wait_stop(page, reason, timeout=20000):
    page.wait_for_function(f"{STOP}.startsWith('{reason} ')", timeout=timeout)


def test_breakpoint_on_the_out_line_run_step_lamp_and_arm(page, lab_server, tmp_path):
    url, server = lab_server(Session.for_step(50, [21, 3]))
    errors = []
    page.on("pageerror", lambda exc: errors.append(str(exc)))
    page.goto(page_url(server))
    page.wait_for_selector("#listing .line.current")
    assert "CALL    STEP" in page.text_content("#listing .line.current")
    page.click(OUT_LINE)
    page.wait_for_selector("#listing .line.bp")
    assert page.locator("#listing .line.bp").count() == 1
    page.click("#btn-run")
    wait_stop(page, "breakpoint")
    # STEP's first OUT (C),D begins at T = 2207 (its strobe, 10 T later, is the
    # card's first latch at 2217: StepRunner's latch_writes[0] = 2200 after STEP's 17).
    assert page.text_content("#clock-t") == "2207"
    assert "(line 140)" in page.text_content("#stop-text")
    assert "SEND IT OUT" in page.text_content("#listing .line.current")
    assert page.locator(".lamp.on").count() == 0          # the card is still all off
    side = page.get_attribute("#side-arm", "points")
    top = page.get_attribute("#top-arm", "points")
    shot(page, tmp_path, "lab_breakpoint.png")
    page.click("#btn-step")
    page.wait_for_function("document.querySelectorAll('.lamp.on').length === 2")
    assert page.text_content("#clock-t") == "2219"
    lit = page.eval_on_selector_all(".lamp.on", "ls => ls.map(l => [l.dataset.motor, l.dataset.winding])")
    assert lit == [["0", "1"], ["0", "3"]]                 # pattern 5: windings 1 and 3 (Table 16)
    assert page.get_attribute("#top-arm", "points") != top  # the base turned one half-step
    assert page.get_attribute("#side-arm", "points") == side
    assert page.locator("#registers td.changed").count() >= 1
    assert "OUT 98H <- 05H at T=2217" in page.text_content("#instruction")
    strobe = page.locator("#cycles tr.strobe")                      # the cycle engine's view
    assert strobe.count() == 1 and strobe.text_content() == "22170698" + "05" + "-w-i--"
    shot(page, tmp_path, "lab_step.png")
    # run on (the breakpoint is hit again on the next base step), then clear it and finish
    page.click("#btn-run")
    wait_stop(page, "breakpoint")
    page.click(OUT_LINE)
    page.wait_for_function("document.querySelectorAll('#listing .line.bp').length === 0")
    page.click("#btn-run")
    wait_stop(page, "halt")
    assert page.locator("#timeline .tick").count() == 24          # 21 base + 3 shoulder
    assert "2.7" in page.text_content("#timeline")                # base periods labelled, ms
    shot(page, tmp_path, "lab_halt.png")
    assert errors == []


def test_tabs_reload_and_a_closed_tab_share_one_state(browser, lab_server):
    # a move long enough (2000 steps: 320 slices of 30,000 T) that the other
    # tab, polling every 700 ms, sees the run going on: 200 steps ran in 33
    # slices, a few hundred ms at full speed, and a loaded CI machine missed it
    url, server = lab_server(Session.for_step(50, [2000, 30]))
    first, second = browser.new_page(), browser.new_page()
    for p in (first, second):
        p.goto(page_url(server))
        p.wait_for_selector("#listing .line.current")
    first.click("#btn-step")
    first.wait_for_function("document.getElementById('clock-t').textContent === '17'")
    second.wait_for_function("document.getElementById('clock-t').textContent === '17'")
    second.reload()
    second.wait_for_function("document.getElementById('clock-t').textContent === '17'")
    # a run started in one tab, the tab closed mid-run: the server stays consistent
    first.click("#btn-run")
    first.wait_for_function("Number(document.getElementById('clock-t').textContent) > 50000")
    # the other tab says the machine is running, not 'budget at ...'
    second.wait_for_function(f"{STOP}.startsWith('running (run) at ')")
    first.close()
    # a run request already on its way when the tab closed may still be served:
    # wait until the clock stands still (no request in flight) before reading it
    import time
    t_after_close = None
    while True:
        with server.lab.lock:
            t_now = server.lab.session.cpu.tstates
            pc = server.lab.session.cpu.get_state()["pc"]
            idle = server.lab.busy == 0
        if idle and t_now == t_after_close:
            break
        t_after_close = t_now
        time.sleep(0.3)
    second.wait_for_function(f"Number(document.getElementById('clock-t').textContent) >= {t_after_close}")
    second.click("#btn-step")
    second.wait_for_function(f"Number(document.getElementById('clock-t').textContent) > {t_after_close}")
    with server.lab.lock:
        session = server.lab.session
        assert session.last_stop.reason == "step" and session.last_stop.instructions == 1
        assert session.previous_registers["PC"] == pc
    second.close()


def test_assembly_program_and_the_screen(page, lab_server, tmp_path):
    url, server = lab_server(Session.for_step(50, [21, 3]))
    page.goto(page_url(server))
    page.wait_for_selector("#listing .line.current")
    page.click("#btn-source")
    page.click("#btn-assemble")
    page.wait_for_function("document.getElementById('title').textContent === '<lab>'")
    page.click("#btn-run")
    wait_stop(page, "halt")
    assert page.text_content("#screen").startswith("HELLO FROM THE LAB")
    assert page.locator(".lamp.on").count() == 2     # base latch 5 at the end
    # a BASIC program from the page: the program's lines as the listing, Run, the
    # screen shows what it printed, the arm moved as its @STEPs asked
    page.click("#btn-basic")
    page.fill("#basic-text", '10 PRINT "HELLO ARM"\n20 @STEP 60,30,-8\n30 @READ A,B\n40 PRINT A;B\n')
    page.click("#btn-basic-load")
    page.wait_for_function("document.getElementById('title').textContent === 'program.bas'")
    assert page.locator("#btn-step").is_hidden()
    page.click("#btn-run")
    page.wait_for_function(f"{STOP} === 'BASIC: ended'")
    screen = [row.rstrip() for row in page.text_content("#screen").split("\n")]
    assert screen[:3] == ["HELLO ARM", " 30 -8", ""]
    assert page.locator("#btn-cont").is_visible()            # CONT, for a BASIC program
    shot(page, tmp_path, "lab_basic.png")
    assert page.text_content("#arm-text").endswith("steps 30,-8,0,0,0,0")
    assert page.locator("#timeline .tick").count() == 38


def test_the_worlds_boxes_in_both_views(page, lab_server):
    url, server = lab_server(Session.for_step(50, [21, 3], boxes=["A=8,-3,2,1,1,30"]))
    page.goto(page_url(server))
    page.wait_for_selector("#arm-top polygon.box")
    assert page.locator("#arm-side rect.box").count() == 1
    assert page.text_content("#arm-top") .count("A") >= 1


# -- issue 23's lab list, in the browser -------------------------------------------

def text(page, selector):
    return page.text_content(selector)


def test_the_teaching_panes_flags_fields_bytes_watches_memory_registers_breakpoints(
        page, lab_server, tmp_path):
    url, server = lab_server(Session.for_step(50, [21, 3]))
    errors = []
    page.on("pageerror", lambda exc: errors.append(str(exc)))
    page.goto(page_url(server))
    page.wait_for_selector("#listing .line.current")
    # the flags in Z-80 order, bit 7 to bit 0 (F = FFH at power-on here: all set)
    assert page.eval_on_selector_all("#flags span", "s => s.map(x => x.textContent)") == \
        ["S", "Z", "5", "H", "3", "P/V", "N", "C"]
    # listing bytes as loaded, where an operand names a label: LD (MAX),HL is 22 E2 7F
    with server.lab.lock:
        session = server.lab.session
        lines = [(ln.index, ln.address, ln.data) for ln in session.lines if ln.code]
        memory = {i: session.read(a, len(d)) for i, a, d in lines}
    shown = page.eval_on_selector_all(
        "#listing .line.code", "ls => ls.map(l => [Number(l.dataset.index), l.querySelector('.obj').textContent])")
    assert {i: bytes.fromhex(obj) for i, obj in shown} == memory
    assert ["22E27F" in obj for _, obj in shown].count(True) >= 1
    # a negative joint from the header; after a reload the fields show the loaded @STEP
    page.fill("#step-d", "60")
    page.fill("#step-j", "-5,0,2")
    page.click("#btn-load-step")
    page.wait_for_function("document.getElementById('title').textContent === '@STEP 60,-5,0,2'")
    page.reload()
    page.wait_for_selector("#listing .line.current")
    page.wait_for_function("document.getElementById('step-j').value === '-5,0,2'")
    assert page.input_value("#step-d") == "60"
    # watches, the memory box and a register edited in place
    page.fill("#watch-expr", "[CONT]")
    page.click("#watch-form button")
    page.wait_for_selector("#watches tr")
    with server.lab.lock:
        cont = server.lab.session.evaluate("[CONT]")
    assert text(page, "#watches td.value") == f"{cont:02X}H ({cont})"
    page.fill("#memory-addr", "CONT")
    page.fill("#memory-len", "16")
    page.click("#memory-form button")
    page.wait_for_function("document.getElementById('memory-box').textContent.includes('CONT')")
    assert f"{cont:02X} 00" in text(page, "#memory-box")
    page.dblclick("#reg-HL")
    page.fill("#reg-HL input", "1234")
    page.press("#reg-HL input", "Enter")
    page.wait_for_function("document.getElementById('reg-HL').textContent === '1234'")
    with server.lab.lock:
        assert server.lab.session.cpu.get_state()["h"] == 0x12
    # a write breakpoint from the form, listed, hit, then deleted from the list
    page.select_option("#break-kind", "write")
    page.fill("#break-where", "MAX")
    page.click("#break-form button")
    page.wait_for_selector("#break-list tr[data-id]")
    assert "write 7FE2H (MAX)" in text(page, "#break-list")
    page.select_option("#speed", "max")
    page.click("#btn-run")
    wait_stop(page, "watch")
    assert "hits 1" in text(page, "#break-list")
    page.click("#break-list tr[data-id] button")
    page.wait_for_function("!document.querySelector('#break-list tr[data-id]')")
    # a tstate breakpoint in the past is refused with the reason
    page.select_option("#break-kind", "tstate")
    page.fill("#break-where", "5")
    page.click("#break-form button")
    page.wait_for_selector("#error:not([hidden])")
    assert "already past" in text(page, "#error")
    shot(page, tmp_path, "lab_teaching_panes.png")
    assert errors == []


def test_run_speed_stop_halt_and_the_step_counts(page, lab_server, tmp_path):
    from emu.trs80.clock import CLOCK_HZ

    url, server = lab_server(Session.for_step(20, [0, 60]))     # D=20: the shoulder slips
    page.goto(page_url(server))
    page.wait_for_selector("#listing .line.current")
    page.select_option("#speed", "0.01")                        # 1/100 of real time
    page.click("#btn-run")
    page.wait_for_function(f"{STOP}.startsWith('running (run)')")
    page.wait_for_timeout(600)
    page.click("#btn-stop")
    wait_stop(page, "stopped")
    with server.lab.lock:
        t = server.lab.session.cpu.tstates
    # paced: at 1/100 about 17,700 T a second of wall time; never the full 30,000 T slices
    # of 'max' (a bound from the pacing itself, not a timing of this machine)
    assert 0 < t < CLOCK_HZ * 0.01 * 10
    assert text(page, "#stop-text").startswith("stopped at ")
    page.select_option("#speed", "max")
    page.click("#btn-run")
    wait_stop(page, "halt")
    with server.lab.lock:
        session = server.lab.session
        halt_at = session.shown_pc()
        counts = session.step_counts()["total"]
        assert session.read(halt_at, 1) == b"\x76"           # the HALT itself, not past it
    assert text(page, "#stop-text").startswith(f"halt at {halt_at:04X}H")
    assert "HALT" in text(page, "#listing .line.current")
    assert counts["slipped"] > 0
    assert text(page, "#count-slipped") == str(counts["slipped"])
    assert text(page, "#count-made") == str(counts["made"])
    assert page.locator("#timeline .tick.lost").count() == counts["slipped"] + counts["stalled"] \
        + counts["indeterminate"]
    page.click("#btn-run")
    page.wait_for_function(f"{STOP}.includes('the CPU is halted')")
    shot(page, tmp_path, "lab_counts_halt.png")


def test_assembly_errors_one_a_line_and_marked_in_the_source(page, lab_server, tmp_path):
    url, server = lab_server(Session.for_step(50, [21, 3]))
    page.goto(page_url(server))
    page.wait_for_selector("#listing .line.current")
    page.click("#btn-source")
    page.fill("#source-text", " ORG 4200H\n LD A,\n NOP\n JP NOWHERE\n FOO\n END\n")
    page.click("#btn-assemble")
    page.wait_for_selector("#asm-errors li")
    items = page.eval_on_selector_all("#asm-errors li", "ls => ls.map(l => l.textContent)")
    assert items == ["line 2, column 7: missing operand", "line 4, column 5: undefined symbol NOWHERE",
                     "line 5, column 2: unknown mnemonic FOO"]
    marked = page.eval_on_selector_all("#asm-marked .bad", "ls => ls.map(l => Number(l.dataset.line))")
    assert marked == [2, 4, 5]
    assert page.evaluate("document.getElementById('source-dialog').open")
    assert "\n" in text(page, "#error")                          # one error a line there too
    shot(page, tmp_path, "lab_assembly_errors.png")
    page.click("#asm-errors li:nth-child(2)")
    assert page.evaluate("(() => { const a = document.getElementById('source-text');"
                         " return a.value.slice(a.selectionStart, a.selectionEnd); })()") == " JP NOWHERE"


@pytest.mark.parametrize("width, height, projector", [(1280, 720, True), (1280, 720, False),
                                                      (1000, 800, False),
                                                      (700, 900, True)])
def test_projector_mode_and_narrow_windows_never_scroll_sideways(browser, lab_server, tmp_path,
                                                                 width, height, projector):
    url, server = lab_server(Session.for_step(50, [21, 3]))
    page = browser.new_page()
    page.set_viewport_size({"width": width, "height": height})
    try:
        page.goto(page_url(server) + ("&projector=1" if projector else "&projector=0"))
        page.wait_for_selector("#listing .line.current")
        page.click("#btn-run")
        wait_stop(page, "halt")
        assert page.evaluate("document.body.classList.contains('projector')") == projector
        assert page.evaluate("document.documentElement.scrollWidth <= window.innerWidth")
        # the six motors' lamps in one row each (no wrap): every motor's four lamps at one height
        tops = page.eval_on_selector_all(
            ".motor", "ms => ms.map(m => new Set([...m.querySelectorAll('.lamp')].map(l => l.getBoundingClientRect().top)).size)")
        assert tops == [1] * 6
        if projector:
            size = page.evaluate("parseFloat(getComputedStyle(document.getElementById('listing')).fontSize)")
            label = page.evaluate("Number(document.querySelector('#timeline text.period, #timeline text')"
                                  ".getAttribute('font-size'))")
            assert size >= 16 and label >= 14
        # the screen pane is whole: 64 columns visible in its box or scrollable inside it
        box = page.evaluate("(() => { const b = document.querySelector('.screen-box').getBoundingClientRect();"
                            " return [b.left, b.right]; })()")
        assert box[0] >= 0 and box[1] <= width
        shot(page, tmp_path, f"lab_{'projector' if projector else 'normal'}_{width}x{height}.png")
    finally:
        page.close()


def test_a_stopped_server_is_said_in_words(page, lab_server):
    url, server = lab_server(Session.for_step(50, [21, 3]))
    page.goto(page_url(server))
    page.wait_for_selector("#listing .line.current")
    server.shutdown()
    server.server_close()
    page.click("#btn-step")
    page.wait_for_selector("#error:not([hidden])")
    assert text(page, "#error").startswith("The lab server has stopped")
    assert "Failed to fetch" not in text(page, "#error")


def test_basic_live_keys_for_set_and_the_current_line(page, lab_server, tmp_path):
    # @SET reads the page's keys (Figure 30): the computer's 1 key held turns the
    # base, the on-screen 0 ends manual mode; the line running is highlighted
    session = Session.for_basic(text="10 @SET\n20 @READ A\n30 PRINT A\n40 STOP\n")
    url, server = lab_server(session)
    folder = tmp_path / "programs"
    folder.mkdir()
    (folder / "table05.bas").write_text("10 @RESET\n20 @SET\n")
    server.lab.root = str(folder)
    page.goto(page_url(server))
    # the BASIC dialog offers the programs of the lab's folder (the manual's, in examples/)
    page.click("#btn-basic")
    page.wait_for_selector("#basic-programs option:has-text('table05.bas')", state="attached")
    page.select_option("#basic-programs", label="table05.bas")
    assert page.input_value("#basic-text") == "10 @RESET\n20 @SET\n"
    page.keyboard.press("Escape")
    page.wait_for_selector("#set-keys button[data-key='Q']")
    assert page.locator("#set-keys button").count() == 13          # 1-6, 0, Q-Y
    assert page.locator("#listing .line.current").count() == 0      # before RUN: none
    page.click("#btn-run")
    page.wait_for_function("document.querySelector('#listing .line.current .no')"
                           "?.textContent === '10'")
    page.keyboard.down("1")
    page.wait_for_function("document.getElementById('keys-held').textContent"
                           ".startsWith('held: 1')")
    page.wait_for_function("/steps -[1-9]/.test(document.getElementById('arm-text').textContent)")
    assert page.locator("#set-keys button.down[data-key='1']").count() == 1
    shot(page, tmp_path, "lab_set_keys.png")
    page.keyboard.up("1")
    zero = page.locator("#set-keys button[data-key='0']")
    zero.hover()
    page.mouse.down()
    page.wait_for_function(f"{STOP} === 'BASIC: stopped: BREAK IN 40'")
    page.mouse.up()
    page.wait_for_function("document.querySelector('#listing .line.current .no')"
                           "?.textContent === '40'")
    # @READ prints the base's register: the steps commanded while 1 was held
    # (how many depends on how long the browser held it); the motor turned as
    # many, or fewer once it met its end stop
    moved = session.arm.positions[0]
    register = int(page.text_content("#screen").split("\n")[0].strip())
    assert register <= moved < 0
    presses = [(kind, key) for _, kind, key in session.key_log]
    assert presses[:3] == [("press", "1"), ("release", "1"), ("press", "0")]
