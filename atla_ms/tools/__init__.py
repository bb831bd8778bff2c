"""Tool library: procedural models of the paper's 36 tools, the mesh importer, and loading into SAPIEN."""

from atla_ms.tools.library import SPLITS, Tool, ToolError, get_tool, list_tools, tool_names

__all__ = ["SPLITS", "Tool", "ToolError", "get_tool", "list_tools", "tool_names"]
