"""ftastar: field-theory-guided A* path planning for autonomous underwater vehicles.

Data flows one way: scenario -> world -> fields -> planner -> path post-processing
-> metrics / simulation -> report.  All quantities are SI (metres, seconds,
radians) unless a name says otherwise (``*_deg``).
"""

__version__ = "0.1.0"
