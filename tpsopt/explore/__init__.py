"""``tpsopt explore``: a live design explorer in the browser (Bokeh's server on 127.0.0.1).

``controls`` and ``evaluation`` are plain Python (what the page shows, from the library's own
functions); ``workers`` runs evaluations newest-first and a problem's solve in a child process;
``page`` is the only module that knows Bokeh's models; ``server`` serves the page and guards it.
"""
