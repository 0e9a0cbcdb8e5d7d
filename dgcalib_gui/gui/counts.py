"""The image counts the window shows, honest about strips that are off (numpy, no Qt).

Every matched image is in exactly one of: used in the block estimate; a
rejected outlier; excluded by the project (``images.exclude``); in a strip
switched off (``strips.disabled``); in a gross strip left out of the block
estimate; in no strip. The outliers counted are those of strips that are on
(an outlier in a strip that is off is off with its strip), and among them
those forced in (``images.include``, so used).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class ImageCounts:
    """The partition of a result's images (see the module)."""

    matched: int
    used: int
    outliers: int          # flagged, in strips on (forced-in ones included)
    forced_in: int         # of those, forced in: used
    rejected: int          # outliers not forced in: not used
    excluded: int          # by the project, in strips on
    in_strips_off: int     # images of strips switched off
    strips_off: int
    in_gross_strips: int   # images of gross strips left out
    gross_strips: int
    no_strip: int

    def total(self) -> int:
        """The sum of the partition's parts: ``matched``."""
        return (self.used + self.rejected + self.excluded + self.in_strips_off
                + self.in_gross_strips + self.no_strip)


def image_counts(result) -> ImageCounts:
    """The counts of a :class:`~dgcalib_gui.core.calibration.CalibrationResult`."""
    si = np.asarray(result.strip_index, np.intp)
    n_strips = len(result.strips)
    enabled = np.array([st.enabled for st in result.strips], bool)
    gross = np.array([st.enabled and st.gross and not st.forced for st in result.strips], bool)
    in_strip = si >= 0
    s = np.where(in_strip, si, 0)
    off = in_strip & ~enabled[s] if n_strips else np.zeros(si.size, bool)
    left_out = in_strip & gross[s] if n_strips else np.zeros(si.size, bool)
    on = in_strip & ~off & ~left_out
    excluded = result.excluded & on
    outlier = result.outlier & on & ~result.excluded
    forced = outlier & result.included
    return ImageCounts(
        matched=int(si.size), used=int(np.count_nonzero(result.used)),
        outliers=int(np.count_nonzero(outlier)), forced_in=int(np.count_nonzero(forced)),
        rejected=int(np.count_nonzero(outlier & ~forced)),
        excluded=int(np.count_nonzero(excluded)), in_strips_off=int(np.count_nonzero(off)),
        strips_off=int(np.count_nonzero(~enabled)),
        in_gross_strips=int(np.count_nonzero(left_out)), gross_strips=int(gross.sum()),
        no_strip=int(np.count_nonzero(~in_strip)))


def _strips(n: int) -> str:
    return f"{n} strip" + ("" if n == 1 else "s")


def counts_html(c: ImageCounts, unmatched: tuple[list, list]) -> str:
    """The results dock's line of counts (rich text)."""
    parts = [f"<b>{c.matched}</b> images matched", f"<b>{c.used}</b> used",
             f"<b style='color:#E41A1C'>{c.outliers}</b> outliers"
             + (f" ({c.forced_in} forced in)" if c.forced_in else ""),
             f"<b>{c.excluded}</b> excluded"]
    if c.strips_off:
        parts.append(f"<b>{c.in_strips_off}</b> off with their {_strips(c.strips_off)} off")
    if c.gross_strips:
        parts.append(f"<b>{c.in_gross_strips}</b> in {_strips(c.gross_strips)} left out "
                     "(gross)")
    if c.no_strip:
        parts.append(f"<b>{c.no_strip}</b> in no strip")
    return (", ".join(parts) + f"; unmatched: {len(unmatched[0])} AT only, "
            f"{len(unmatched[1])} navigation only")


def counts_tooltip(c: ImageCounts) -> str:
    """What the counts mean, as a tooltip."""
    return ("Every matched image is counted once: used in the block estimate, a rejected "
            "outlier, excluded (images.exclude), off with its strip (strips.disabled), in a "
            "gross strip left out, or in no strip. Outliers are those of the strips that "
            f"are on; forced in (images.include) they are used. Here: {c.used} + "
            f"{c.rejected} + {c.excluded} + {c.in_strips_off} + {c.in_gross_strips} + "
            f"{c.no_strip} = {c.total()}.")
