"""The alphabet list of the panel."""

from __future__ import annotations

import bpy


def chalk_text(item) -> str:
    """The chalk's error and how much of the drawing touches the board, e.g. "1.2 98%"."""
    if item.contact_share < 0:
        return "-"
    error = "none" if item.chalk_error < 0 else f"{item.chalk_error:.1f}"
    return f"{error} {item.contact_share * 100:.0f}%"


class ARMRL_UL_alphabet(bpy.types.UIList):
    """Learned figures: name, chalk error and contact, max vertex error, steps / optimum"""

    bl_idname = "ARMRL_UL_alphabet"

    def draw_item(self, context, layout, data, item, icon, active_data, active_propname, index=0, flt_flag=0):
        if self.layout_type in {'DEFAULT', 'COMPACT'}:
            row = layout.row(align=True)
            split = row.split(factor=0.34, align=True)
            split.prop(item, "name", text="", emboss=False,
                       icon='CHECKMARK' if item.complete else 'ERROR')
            split = split.split(factor=0.45, align=True)
            split.label(text=chalk_text(item))
            split = split.split(factor=0.5, align=True)
            split.label(text=f"{item.max_vertex_error:.1f}")
            optimum = "?" if item.optimal_steps < 0 else str(item.optimal_steps)
            split.label(text=f"{item.steps}/{optimum}")
        elif self.layout_type == 'GRID':
            layout.alignment = 'CENTER'
            layout.label(text=item.name)


CLASSES = (
    ARMRL_UL_alphabet,
)
