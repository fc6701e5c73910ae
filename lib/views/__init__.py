"""Pure views, one module per tool: edits (document in, new document out), ``scene(...)`` as
drawing primitives, and hit tests with a stated priority. ``draw`` is the one backend that turns
primitives into canvas calls, SVG and PNG. No widget imports here: the unit tests exercise this.
"""
