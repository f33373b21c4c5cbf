#include "io/xdmf.h"

#include <cstdio>
#include <sstream>

#include "core/error.h"
#include "core/text.h"

namespace proheart {

XdmfDataItem xdmf_item(const h5::File& f, const std::string& h5_file, const std::string& dataset) {
  const h5::DatasetInfo info = f.info(dataset);
  XdmfDataItem item;
  item.h5_file = h5_file;
  item.dataset = dataset;
  item.dims = info.dims;
  switch (info.dtype) {
    case h5::DType::float64: item.number_type = "Float"; item.precision = 8; break;
    case h5::DType::float32: item.number_type = "Float"; item.precision = 4; break;
    case h5::DType::int8: item.number_type = "Char"; item.precision = 1; break;
    case h5::DType::uint8: item.number_type = "UChar"; item.precision = 1; break;
    case h5::DType::int16: item.number_type = "Int"; item.precision = 2; break;
    case h5::DType::uint16: item.number_type = "UInt"; item.precision = 2; break;
    case h5::DType::int32: item.number_type = "Int"; item.precision = 4; break;
    case h5::DType::uint32: item.number_type = "UInt"; item.precision = 4; break;
    case h5::DType::int64: item.number_type = "Int"; item.precision = 8; break;
    case h5::DType::uint64: item.number_type = "UInt"; item.precision = 8; break;
    default: throw InputError(f.name(), dataset, "cannot describe a non-numeric dataset in XDMF");
  }
  return item;
}

namespace {

std::string dims_string(const std::vector<std::uint64_t>& d) {
  std::string s;
  for (std::size_t i = 0; i < d.size(); ++i) s += (i ? " " : "") + std::to_string(d[i]);
  return s.empty() ? "1" : s;
}

void data_item(std::ostringstream& o, const XdmfDataItem& d, const std::string& indent) {
  o << indent << "<DataItem Dimensions=\"" << dims_string(d.dims) << "\" NumberType=\"" << d.number_type
    << "\" Precision=\"" << d.precision << "\" Format=\"HDF\">" << xml_escape(d.h5_file) << ":" << xml_escape(d.dataset)
    << "</DataItem>\n";
}

void grid(std::ostringstream& o, const XdmfGrid& g, const std::string& in) {
  o << in << "<Grid Name=\"" << xml_escape(g.name) << "\" GridType=\"Uniform\">\n";
  if (g.time_ms) {
    char buf[64];
    std::snprintf(buf, sizeof buf, "%.17g", *g.time_ms);
    o << in << "  <Time Value=\"" << buf << "\"/>\n";
  }
  const std::uint64_t ncells = g.cells.dims.empty() ? 0 : g.cells.dims[0];
  const std::uint64_t per = g.cells.dims.size() > 1 ? g.cells.dims[1] : 1;
  o << in << "  <Topology TopologyType=\"" << g.topology_type << "\" NumberOfElements=\"" << ncells
    << "\" NodesPerElement=\"" << per << "\">\n";
  data_item(o, g.cells, in + "    ");
  o << in << "  </Topology>\n" << in << "  <Geometry GeometryType=\"XYZ\">\n";
  data_item(o, g.points, in + "    ");
  o << in << "  </Geometry>\n";
  for (const auto& a : g.attributes) {
    o << in << "  <Attribute Name=\"" << xml_escape(a.name) << "\" AttributeType=\"" << a.type << "\" Center=\"" << a.center
      << "\">\n";
    data_item(o, a.data, in + "    ");
    o << in << "  </Attribute>\n";
  }
  o << in << "</Grid>\n";
}

}  // namespace

std::string xdmf_document(const std::vector<XdmfGrid>& grids, bool temporal, const std::string& collection_name) {
  PROHEART_ASSERT(temporal || grids.size() == 1, "a non-temporal XDMF document holds one grid");
  std::ostringstream o;
  o << "<?xml version=\"1.0\" ?>\n<Xdmf Version=\"3.0\">\n  <Domain>\n";
  if (temporal) {
    o << "    <Grid Name=\"" << xml_escape(collection_name) << "\" GridType=\"Collection\" CollectionType=\"Temporal\">\n";
    for (const auto& g : grids) grid(o, g, "      ");
    o << "    </Grid>\n";
  } else {
    grid(o, grids.front(), "    ");
  }
  o << "  </Domain>\n</Xdmf>\n";
  return o.str();
}

std::filesystem::path xdmf_path_for(const std::filesystem::path& h5) {
  std::filesystem::path p = h5;
  p.replace_extension(".xdmf");
  return p;
}

}  // namespace proheart
