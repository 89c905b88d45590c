"""`literal_text` without building every tick: the same texts literal, the same PNG bytes."""

import io

import numpy as np

from jitterlab.io import literal_text


def _previous_literal_text(fig):
    """The implementation before: every Text but the tick labels and offset texts."""
    from matplotlib.text import Text

    ticks = set()
    for ax in fig.axes:
        for axis in (ax.xaxis, ax.yaxis):
            for tick in axis.get_major_ticks() + axis.get_minor_ticks():
                ticks.update((id(tick.label1), id(tick.label2)))
            ticks.add(id(axis.offsetText))
    for t in fig.findobj(Text):
        if id(t) not in ticks:
            t.set_parse_math(False)
    return fig


def _figure():
    from matplotlib.figure import Figure

    fig = Figure(figsize=(6, 4), layout="constrained")
    ax1, ax2 = fig.subplots(2, 1)
    f = np.geomspace(1e-3, 20, 400)
    ax1.loglog(f, 1 / (1 + f ** 2), label="a $5 controller")      # a lone $ in a user's name
    ax1.set_title("loop of $odd")
    ax1.set_xlabel("frequency [Hz]")
    ax1.legend(title="controller $x")
    ax2.plot(f, 1e-6 * np.sin(f), label="V1")
    ax2.annotate("peak $", (1.0, 0.0))
    fig.suptitle("scenario $a$b$")
    return fig


def _png(fig):
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    FigureCanvasAgg(fig)
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=60)
    return buf.getvalue()


def test_literal_text_equals_the_previous_walk():
    from matplotlib.text import Text

    new, old = literal_text(_figure()), _previous_literal_text(_figure())
    flags = lambda fig: [t.get_parse_math() for t in fig.findobj(Text)]  # noqa: E731
    assert flags(new) == flags(old)
    assert True in flags(new) and False in flags(new)  # tick labels keep mathtext, the rest do not
    assert _png(literal_text(_figure())) == _png(_previous_literal_text(_figure()))
