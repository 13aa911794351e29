"""Figures: one house style (``style``: Agg backend, paper column widths, provenance stamped into
every file), the paper's panels (``panels``) and figures (``paper_figures``: Figs. 1e-5), and the
studies' figures (``study_figures``). Arrays and tables in, figures out; nothing here reads files."""
from .panels import (
                            band_edges_along_chain,
                            contact_law,
                            dimer_dispersion,
                            log_norm,
                            mode_shapes,
                            psd_map,
                            spacetime,
)
from .paper_figures import Fig5Inputs, PSDPanel, fig1e, fig2, fig3, fig4, fig5
from .study_figures import (
                            PROBLEM_LABELS,
                            WSL_COLORS,
                            amplitude_figure,
                            angle_tolerance_figure,
                            calibration_figure,
                            noise_sweep_figure,
                            tolerance_budget_figure,
                            work_precision_figure,
)
from .style import (
                            CMAP_PSD,
                            CMAP_VELOCITY,
                            COLORS,
                            DOUBLE_COLUMN_IN,
                            SINGLE_COLUMN_IN,
                            STYLE,
                            colorbar,
                            figure,
                            metadata,
                            panel_label,
                            plt,
                            read_png_metadata,
                            save,
)

__all__ = ["Fig5Inputs", "PSDPanel", "CMAP_PSD", "CMAP_VELOCITY", "COLORS", "DOUBLE_COLUMN_IN", "PROBLEM_LABELS", "SINGLE_COLUMN_IN", "STYLE",
           "WSL_COLORS", "amplitude_figure", "angle_tolerance_figure", "band_edges_along_chain", "calibration_figure",
           "colorbar", "contact_law", "dimer_dispersion", "fig1e", "fig2", "fig3", "fig4", "fig5", "figure",
           "log_norm", "metadata", "mode_shapes", "noise_sweep_figure", "panel_label", "plt", "psd_map",
           "read_png_metadata", "save", "spacetime", "tolerance_budget_figure", "work_precision_figure"]
