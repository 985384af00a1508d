"""The values printed in Senator (2006), Tables 1-3, as printed (strings keep the precision).

Vectors are in the paper's coordinate order: {x1, y, x3} for Tables 1 and 3 (our x1, y, x2)
and {x1, u2, y, u4, x5} for Table 2 (our x1, u1, y, u2, x2).  ``None`` marks a cell lost in
the text conversion.  Modal vectors and constrained velocities are keyed by the 1-based mode
number; change-in-velocity rows list every mode.  ``ERRATA`` gives, for entries that do not
recompute, what is wrong, each checked by recomputation (see shared/paper/NOTES.md).
"""

THREE_DOF_ORDER = ("x1", "y", "x2")
FIVE_DOF_ORDER = ("x1", "u1", "y", "u2", "x2")

TABLES = {
    "Table 1": {
        "order": THREE_DOF_ORDER,
        "columns": {
            "table1-identical": {
                "frequency": {1: "0.690874", 2: "1.0", 3: "1.028292"},
                "vector": {1: ("0.15012", "0.16604", "0.15012"), 2: ("1.0", "0", "-1.0"),
                           3: ("1.00372", "-0.05502", "1.00372")},
                "velocity change": {"clock 1 only": ("0.10615", "0.70711", "0.70974"),
                                    "clock 2 only": ("0.10615", "-0.70711", "0.70974"),
                                    "same direction": ("0.21231", "0", "1.41948"),
                                    "opposite direction": ("0", "1.41421", "0")},
                "coupling decay": (("13.04", "0", "-4.08"), ("0", "1.0", "0"), ("-4.08", "0", "2.38")),
                "damped decay": ("13.10", "1", "2.32"),
                "constrained velocity": {1: ("0.001364", "0.001508", "0.001364"), 2: ("1.0", "0", "-1.0"),
                                         3: ("0.439984", "-0.024116", "0.439984")},
            },
            "table1-sluggish": {
                "frequency": {1: "0.690873", 2: "0.999358", 3: "1.028988"},
                "vector": {1: ("0.15258", "0.16604", "0.14771"), 2: ("1.13639", "-0.00878", "-0.84011"),
                           3: ("0.83984", "-0.05385", "1.14563")},
                "velocity change": {"clock 1 only": ("0.09494", "0.70712", "0.52259"),
                                    "clock 2 only": ("0.11698", "-0.66533", "0.90730"),
                                    "same direction": ("0.21192", "0.04179", "1.42989"),
                                    "opposite direction": ("-0.02204", "1.37246", "-0.38470")},
                "coupling decay": (("13.04", "0.63", "-4.03"), ("0.63", "1.06", "-0.29"),
                                   ("-4.03", "-0.29", "2.32")),
                "damped decay": ("13.10", "1.06", "2.26"),
                "constrained velocity": {1: ("0.001383", "0.001506", "0.001339"),
                                         2: ("1.04379", "-0.00807", "-0.77165"),
                                         3: ("0.38002", "-0.02458", "0.51840")},
            },
        },
    },
    "Table 2": {
        "order": FIVE_DOF_ORDER,
        "columns": {
            "table2-identical": {
                "frequency": {3: "0.886", 4: "1.001", 5: "1.018"},
                "vector": {3: ("0.314", "-0.126", "0.118", "-0.126", "0.314"),
                           4: ("1.002", "-0.004", "0", "0.004", "-1.002"),
                           5: ("0.954", "0.043", "-0.049", "0.043", "0.954")},
                "velocity change": {"clock 1 only": ("0.002", "0.015", "0.222", "0.708", "0.675"),
                                    "clock 2 only": ("0.002", "-0.015", "0.222", "-0.708", "0.675"),
                                    "same direction": ("0.004", "0", "0.444", "0", "1.349"),
                                    "opposite direction": ("0", "0.030", "0", "1.417", "0")},
                "constrained velocity": {3: ("0.005", "-0.002", "0.002", "-0.002", "0.005"),
                                         4: ("0.986", "-0.004", "0", "0.004", "-0.986"),
                                         5: ("0.220", "0.010", "-0.011", "0.010", "0.220")},
            },
            "table2-sluggish": {
                "frequency": {3: "0.884", 4: "0.999", 5: "1.019"},
                "vector": {3: ("0.304", "-0.138", "0.118", "-0.116", "0.304"),
                           4: ("1.218", "0.005", "-0.011", "0.012", "-0.714"),
                           5: ("0.656", "0.043", "-0.046", "0.038", "1.191")},
                "velocity change": {"clock 1 only": ("0.001", "0.014", "0.189", "0.758", "0.408"),
                                    "clock 2 only": ("0.003", "-0.017", "0.241", "-0.565", "0.943"),
                                    "same direction": ("0.004", "-0.004", "0.430", "0.193", "1.352"),
                                    "opposite direction": ("-0.002", "0.031", "0.052", "1.323", "0.535")},
                "constrained velocity": {3: ("0.004", "-0.002", "0.002", "-0.002", "0.004"),
                                         4: ("0.933", "0.004", "-0.009", "0.009", "-0.547"),
                                         5: ("0.167", "0.011", "-0.012", "0.010", "0.304")},
            },
        },
    },
    "Table 3": {
        "order": THREE_DOF_ORDER,
        "columns": {
            "table3-identical": {
                "frequency": {1: "0.189684", 2: "1.0", 3: "1.001111"},
                "vector": {1: ("0.00173", "0.04670", "0.00173"), 2: ("1.0", "0", "-1.0"),
                           3: ("1.00107", "-0.00224", "1.00107")},
                "velocity change": {"clock 1 only": ("0.00122", "0.70711", "0.70786"),
                                    "clock 2 only": ("0.00122", "-0.70711", "0.70786"),
                                    "same direction": ("0.00244", "0", "1.41573"),
                                    "opposite direction": ("0", "1.41421", "0")},
                "coupling decay": (("1.028", "0", "-0.024"), ("0", "1.0", "0"), ("-0.024", "0", "1.002")),
                "damped decay": ("1.028", "1.0", "1.002"),
                "constrained velocity": {1: ("0.000001", "0.000015", "0.000001"), 2: ("1.0", "0.0", "-1.0"),
                                         3: ("1.00099", "-0.00224", "1.00099")},
            },
            "table3-sluggish": {
                "frequency": {1: "0.189684", 2: "0.996052", 3: "1.005112"},
                "vector": {1: ("0.00174", "0.04670", "0.00171"), 2: ("1.40874", "-0.00149", "-0.08638"),
                           3: ("0.08745", "-0.00168", "1.41588")},
                "velocity change": {"clock 1 only": ("0.00108", "0.87659", "0.05442"),
                                    "clock 2 only": ("0.00136", "-0.06841", "1.12132"),
                                    "same direction": ("0.00244", "0.80819", "1.17574"),
                                    "opposite direction": ("-0.00027", "0.94500", "-1.06690")},
                "coupling decay": (("1.028", "-0.015", "-0.019"), ("-0.015", "1.075", "0.010"),
                                   ("-0.019", "0.010", "0.926")),
                "damped decay": (None, "1.075", "0.926"),
                "constrained velocity": {1: ("0.000001", "0.000015", "0.000001"),
                                         2: ("0.87270", "-0.00092", "-0.05351"),
                                         3: ("0.07883", "-0.00151", "1.27628")},
            },
        },
    },
}

ERRATA = {
    ("table1-sluggish", "vector", "mode 3", "y"):
        "printed -0.05385; recomputes as -0.05432 (paper notes)",
    **{("table1-sluggish", "coupling decay", pair, "C_w"):
       "sign: printed for the mode vector -x(2), not the printed x(2); the magnitude recomputes"
       for pair in ("(1,2)", "(2,1)", "(2,3)", "(3,2)")},
    ("table2-sluggish", "vector", "mode 3", "x2"):
        "printed 0.304 (as x1); recomputes as 0.30486, every other entry of the column agrees",
    ("table2-sluggish", "velocity change", "same direction", "mode 1"):
        "printed as the sum of the rounded rows (0.001 + 0.003); recomputes as 0.00455",
    ("table2-sluggish", "velocity change", "same direction", "mode 4"):
        "printed as the sum of the rounded rows (0.758 - 0.565); recomputes as 0.19249",
    ("table3-sluggish", "velocity change", "same direction", "mode 3"):
        "printed as the sum of the rounded rows (0.05442 + 1.12132); recomputes as 1.175734",
    **{("table2-sluggish", "velocity change", "opposite direction", mode):
       "sign: printed with inconsistent signs; computed as row 7 - row 8, as in Table 1 (paper notes)"
       for mode in ("mode 3", "mode 5")},
}
