"""Online estimation on a CAN bus (docs/live.md).

``decode`` (frames -> contract columns with a DBC and a channel map), ``engine`` and ``loop``
(the fixed-rate task on the latest values, ages and timeouts, latency), ``friction`` (the
online friction peak), ``replay`` (a log played onto a bus), ``writer`` (Parquet readable
after a kill), ``session`` (one run: bus, replay thread, engine, output). Nothing is imported
here, so that ``import contactpatch.live`` costs nothing.
"""
