"""Self-contained HTML reports: one ``report.html`` per experiment, upscaling comparison and rendered sequence.

Each page is one file with its CSS and JavaScript inline (small, hand-written,
no CDN, no framework) and its numbers taken from the data it embeds (the
experiment's and the comparison's ``results.json``, the sequence's schedule):
nothing on the page is typed by hand.  Images stay beside the page in the
output folder (relative paths) or are embedded as data URIs (``inline=True``).
Opened from the file system in any current browser; tested in headless
Chromium (``tests/test_html_*.py``, ``docs/html.md``).
"""
from .compare_page import write_compare_page
from .experiment_page import write_experiment_page
from .page import HtmlReportError
from .render_page import write_render_page

__all__ = ["HtmlReportError", "write_compare_page", "write_experiment_page", "write_render_page"]
