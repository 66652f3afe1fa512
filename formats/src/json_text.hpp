#pragma once
/// @file json_text.hpp
/// Internal to diffeomap::formats: JSON text to a document, for every JSON file format (GeoJSON
/// environments, scenarios), with one translation of the parser's errors.

#include <nlohmann/json.hpp>
#include <string>

namespace diffeomap::formats::detail {

/// Parses a whole JSON text.
/// @param text the file's bytes
/// @param file how messages name the file: as the caller's other messages do (environments:
///             the path as given; scenarios: the base name)
/// @throws diffeomap::Error "NAME: byte B: truncated JSON (unexpected end of input)",
///         "NAME: byte B: not valid JSON (the parser's reason)", "NAME: byte B: number 'T'
///         overflows a double" or "NAME: not valid JSON (...)"
nlohmann::json parse_json_text(const std::string& text, const std::string& file);

}  // namespace diffeomap::formats::detail
