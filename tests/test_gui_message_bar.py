"""The message bar on its own: levels, stacking, keys, links, auto-dismiss (no waiting)."""

import pytest
from PySide6.QtWidgets import QStyle, QWidget

from dgcalib_gui.gui import message_bar as mb


@pytest.fixture
def bar(qtbot):
    b = mb.MessageBar()
    page = mb.above(b, QWidget())  # as in the window: the bar across the top of a page
    qtbot.addWidget(page)
    page.resize(600, 200)
    page.show()
    yield b
    del page


def test_most_severe_on_top_stacked_then_queued(bar):
    assert bar.isHidden() and bar.current() is None and bar.text() == ""
    info = bar.info("first info")
    warn = bar.warning("a warning", title="Calibration")
    crit = bar.critical("an error")
    newer_info = bar.info("second info")
    # top: the most severe; among equals the newest
    assert [m.text for m in bar.messages()] == ["an error", "a warning", "second info",
                                                "first info"]
    assert bar.current() is crit and bar.text() == "an error"
    assert [r.message for r in bar.rows] == [crit, warn, newer_info]  # MAX_SHOWN stacked
    assert not bar.more.isHidden() and bar.more.text().startswith("+1 more")
    assert "info: first info" in bar.more.toolTip()
    assert bar.texts()[1] == "Calibration: a warning"
    # closing the top row (its own close button) brings the queued one in
    bar.rows[0].close_button.click()
    assert crit not in bar.messages() and [r.message for r in bar.rows] == [warn, newer_info,
                                                                           info]
    assert bar.more.isHidden()
    bar.dismiss(warn)
    bar.dismiss(newer_info)
    bar.dismiss(info)
    assert bar.isHidden() and bar.rows == []
    _each_level_has_its_style_icon_and_tint(bar)


def _each_level_has_its_style_icon_and_tint(bar):
    style = bar.style()
    want = {mb.INFO: QStyle.StandardPixmap.SP_MessageBoxInformation,
            mb.SUCCESS: QStyle.StandardPixmap.SP_DialogApplyButton,
            mb.WARNING: QStyle.StandardPixmap.SP_MessageBoxWarning,
            mb.CRITICAL: QStyle.StandardPixmap.SP_MessageBoxCritical}
    sheets = set()
    for level, pix in want.items():
        bar.clear()
        bar.push(level, "x")
        row = bar.rows[0]
        size = row.icon.pixmap().size()
        assert row.icon.pixmap().toImage() == style.standardIcon(pix).pixmap(size).toImage()
        assert row.icon.toolTip() == mb.LEVEL_NAMES[level]
        assert mb.TINTS[level][0] in row.styleSheet()
        sheets.add(row.styleSheet())
    assert len(sheets) == 4
    with pytest.raises(ValueError, match="message level 7"):
        bar.push(7, "no such level")


def test_keys_links_and_expiry(bar):
    _a_key_replaces_its_message_and_remove_key(bar)
    bar.clear()
    _links_call_their_action_and_text_is_escaped(bar)
    bar.clear()
    _info_and_success_expire_warnings_stay(bar)
    bar.clear()
    _run_warnings_summarised_once_each(bar)


def _a_key_replaces_its_message_and_remove_key(bar):
    bar.warning("run 1: 3 warnings", key="run")
    other = bar.info("kept")
    bar.warning("run 2: 1 warning", key="run")
    assert [m.text for m in bar.messages()] == ["run 2: 1 warning", "kept"]
    bar.remove_key("run")
    assert bar.messages() == [other]


def _links_call_their_action_and_text_is_escaped(bar):
    clicked = []
    msg = bar.success("wrote <a.json> & b", title="Export",
                      links=[("Open file", lambda: clicked.append("file")),
                             ("Open folder", lambda: clicked.append("folder") or "done")])
    assert bar.links() == ["Open file", "Open folder"]
    html = bar.rows[0].label.text()
    assert "&lt;a.json&gt; &amp; b" in html and "<a.json>" not in html
    # the label's own anchors are what a click emits: take the href from the text
    href = html.split("href='")[2].split("'")[0]
    bar.rows[0].label.linkActivated.emit(href)
    assert clicked == ["folder"]
    assert bar.activate("Open file") is None and clicked == ["folder", "file"]
    assert bar.activate("Open folder", msg) == "done"
    with pytest.raises(KeyError, match="no link 'Show log'"):
        bar.activate("Show log")
    assert bar.text() == "Export: wrote <a.json> & b [Open file] [Open folder]"


def _info_and_success_expire_warnings_stay(bar):
    warn = bar.warning("stays")
    ok = bar.success("goes")
    info = bar.info("goes too")
    for m in (ok, info):
        timer = bar.timer_for(m)
        assert timer is not None and timer.isActive() and timer.isSingleShot()
        assert timer.interval() == mb.AUTO_DISMISS_MS
    assert bar.timer_for(warn) is None
    bar.timer_for(ok).timeout.emit()  # what the timer does, without waiting
    assert bar.messages() == [warn, info]
    bar.expire()
    assert bar.messages() == [warn] and not bar.isHidden()
    # a success queued behind three others starts its countdown only once it is shown
    for k in range(3):
        bar.critical(f"error {k}")
    late = bar.success("queued")
    assert late not in bar.shown() and bar.timer_for(late) is None
    bar.expire()
    assert late in bar.messages()


def _run_warnings_summarised_once_each(bar):
    from types import SimpleNamespace

    from dgcalib_gui.core.diagnostics import Diagnostic
    from dgcalib_gui.gui import feedback

    diag = Diagnostic("strip-gross", "strip 3 is 180.0 deg off the others", "its headings")
    result = SimpleNamespace(diagnostics=[diag], warnings=["time gap in strip 2", str(diag)])
    out = SimpleNamespace(result=result, warnings=[], data=SimpleNamespace(
        report=SimpleNamespace(warnings=["3 AT images without navigation"])))
    w = SimpleNamespace(message_bar=bar)
    msg = feedback.show_run_warnings(w, out)
    # the diagnostic first, each warning once (a diagnostic is also in result.warnings)
    assert msg.text == f"3 warnings: {diag} …" and msg.title == "Calibration"
    assert msg.detail.splitlines() == [f"• {diag}", "• 3 AT images without navigation",
                                       "• time gap in strip 2"]
    result.warnings, result.diagnostics = [], []
    out.data.report.warnings = []
    assert feedback.show_run_warnings(w, out) is None and bar.messages() == []
