// Loads a joistbt BehaviorTree.CPP export in BehaviorTree.CPP itself: registers a dummy
// node for every leaf in <TreeNodesModel> (with the model's typed ports and defaults),
// sets the mission parameters and variables on the root blackboard from the main tree's
// <SubTree> model, runs VerifyXML, creates the main tree and ticks it.
//
//   check_export FILE.xml                 dummy leaves: read every given port, SUCCESS
//   check_export FILE.xml --script FILE   leaves return scripted statuses; prints a trace
//   check_export --builtins               the nodes BT.CPP registers itself, with their ports
//   check_export --facts DIR              what docs/missions.md says of BT.CPP, shown in DIR
//
// A script line is "NAME S R F ...": the statuses the leaf instance NAME returns on its
// successive activations (a condition's ticks; an action's onStart and onRunning calls),
// the last one repeated. The trace has one line per leaf call or halt, "tick NAME event
// status", which tests/mission/btcpp_trace.py compares with joistbt's own run.
//
// Build against a BehaviorTree.CPP 4.x source tree built with cmake (see README.md here).

#include <cstdlib>
#include <fstream>
#include <functional>
#include <iostream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "behaviortree_cpp/bt_factory.h"
#include "behaviortree_cpp/xml_parsing.h"
#include "tinyxml2.h"

#ifndef BTCPP_LIBRARY_VERSION
#define BTCPP_LIBRARY_VERSION "(version unknown)"
#endif

using namespace BT;

namespace
{
struct Port
{
  std::string name, type, def, direction;
  bool has_default = false;
};

struct Model
{
  std::string tag, id;
  std::vector<Port> ports;
};

std::map<std::string, std::vector<char>> g_script;
std::map<std::string, size_t> g_step;
int g_tick = 0;
bool g_tracing = false;

NodeStatus scripted(const std::string& name)
{
  auto it = g_script.find(name);
  if(it == g_script.end() || it->second.empty())
  {
    return NodeStatus::SUCCESS;
  }
  size_t& step = g_step[name];
  char s = it->second[std::min(step, it->second.size() - 1)];
  step++;
  return s == 'R' ? NodeStatus::RUNNING : s == 'F' ? NodeStatus::FAILURE : NodeStatus::SUCCESS;
}

const char* letter(NodeStatus s)
{
  return s == NodeStatus::RUNNING ? "R" : s == NodeStatus::FAILURE ? "F" : "S";
}

void trace(const std::string& name, const char* event, const char* status)
{
  if(g_tracing)
  {
    std::cout << g_tick << " " << name << " " << event << " " << status << "\n";
  }
}

// Reads every port the XML gives this node, with the model's type: a value BT.CPP cannot
// convert, or a blackboard entry that is missing, throws.
void read_inputs(TreeNode& node, const PortsRemapping& given, const std::vector<Port>& ports)
{
  for(const auto& port : ports)
  {
    if(given.count(port.name) == 0)
    {
      continue;
    }
    bool ok = true;
    std::string why;
    if(port.type == "double")
    {
      auto r = node.getInput<double>(port.name);
      ok = bool(r);
      why = ok ? "" : r.error();
    }
    else if(port.type == "int")
    {
      auto r = node.getInput<int>(port.name);
      ok = bool(r);
      why = ok ? "" : r.error();
    }
    else if(port.type == "unsigned int")
    {
      auto r = node.getInput<unsigned>(port.name);
      ok = bool(r);
      why = ok ? "" : r.error();
    }
    else if(port.type == "bool")
    {
      auto r = node.getInput<bool>(port.name);
      ok = bool(r);
      why = ok ? "" : r.error();
    }
    else
    {
      auto r = node.getInput<std::string>(port.name);
      ok = bool(r);
      why = ok ? "" : r.error();
    }
    if(!ok)
    {
      throw RuntimeError("node ", node.name(), ": input port ", port.name, ": ", why);
    }
  }
}

class DummyCondition : public ConditionNode
{
public:
  DummyCondition(const std::string& name, const NodeConfig& config,
                 const std::vector<Port>* ports)
    : ConditionNode(name, config), ports_(ports)
  {}
  NodeStatus tick() override
  {
    read_inputs(*this, config().input_ports, *ports_);
    NodeStatus s = scripted(name());
    if(s == NodeStatus::RUNNING)
    {
      s = NodeStatus::FAILURE;
    }
    trace(name(), "cond", letter(s));
    return s;
  }

private:
  const std::vector<Port>* ports_;
};

class DummyAction : public StatefulActionNode
{
public:
  DummyAction(const std::string& name, const NodeConfig& config,
              const std::vector<Port>* ports)
    : StatefulActionNode(name, config), ports_(ports)
  {}
  NodeStatus onStart() override
  {
    read_inputs(*this, config().input_ports, *ports_);
    NodeStatus s = scripted(name());
    trace(name(), "start", letter(s));
    return s;
  }
  NodeStatus onRunning() override
  {
    NodeStatus s = scripted(name());
    trace(name(), "run", letter(s));
    return s;
  }
  void onHalted() override
  {
    trace(name(), "halt", "-");
  }

private:
  const std::vector<Port>* ports_;
};

PortsList ports_of(const Model& model)
{
  PortsList out;
  for(const auto& p : model.ports)
  {
    std::pair<std::string, PortInfo> port;
    if(p.type == "double")
    {
      port = p.def.empty() ? InputPort<double>(p.name) :
                             InputPort<double>(p.name, std::string(p.def), "");
    }
    else if(p.type == "int")
    {
      port = p.def.empty() ? InputPort<int>(p.name) : InputPort<int>(p.name, std::string(p.def), "");
    }
    else if(p.type == "unsigned int")
    {
      port = p.def.empty() ? InputPort<unsigned>(p.name) :
                             InputPort<unsigned>(p.name, std::string(p.def), "");
    }
    else if(p.type == "bool")
    {
      port = p.def.empty() ? InputPort<bool>(p.name) : InputPort<bool>(p.name, std::string(p.def), "");
    }
    else
    {
      port = p.def.empty() ? InputPort<std::string>(p.name) :
                             InputPort<std::string>(p.name, std::string(p.def), "");
    }
    out.insert(port);
  }
  return out;
}

void set_typed(const Blackboard::Ptr& bb, const Port& p)
{
  if(!p.has_default)
  {
    return;  // no value: the tree reads an entry nobody set
  }
  if(p.type == "double")
  {
    bb->set(p.name, convertFromString<double>(p.def));
  }
  else if(p.type == "int")
  {
    bb->set(p.name, convertFromString<int>(p.def));
  }
  else if(p.type == "unsigned int")
  {
    bb->set(p.name, convertFromString<unsigned>(p.def));
  }
  else if(p.type == "bool")
  {
    bb->set(p.name, convertFromString<bool>(p.def));
  }
  else
  {
    bb->set(p.name, p.def);
  }
}

std::string read_file(const std::string& path)
{
  std::ifstream in(path);
  if(!in)
  {
    throw std::runtime_error("cannot read " + path);
  }
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}
}  // namespace

int main(int argc, char** argv)
{
  if(argc == 2 && std::string(argv[1]) == "--version")
  {
    std::cout << "BehaviorTree.CPP " << BTCPP_LIBRARY_VERSION << "\n";
    return 0;
  }
  if(argc == 2 && std::string(argv[1]) == "--builtins")
  {
    // The nodes a BehaviorTreeFactory registers itself, sorted, one a line, tab-separated:
    // ID, kind, then each port as name|direction|type|default.
    BehaviorTreeFactory factory;
    std::map<std::string, const TreeNodeManifest*> sorted;
    for(const auto& [id, manifest] : factory.manifests())
    {
      sorted[id] = &manifest;
    }
    for(const auto& [id, manifest] : sorted)
    {
      std::cout << id << "\t" << toStr(manifest->type);
      std::map<std::string, std::string> ports;
      for(const auto& [name, info] : manifest->ports)
      {
        ports[name] = toStr(info.direction()) + "|" + info.typeName() + "|" +
                      info.defaultValueString();
      }
      for(const auto& [name, what] : ports)
      {
        std::cout << "\t" << name << "|" << what;
      }
      std::cout << "\n";
    }
    return 0;
  }
  if(argc == 3 && std::string(argv[1]) == "--facts")
  {
    // What docs/missions.md says of BT.CPP itself, shown on small files written to the
    // folder argv[2]; one "name: what happened" line each (check_all.py records them).
    const std::string dir = argv[2];
    std::ofstream(dir + "/lib.xml") << "<root BTCPP_format=\"4\"><BehaviorTree ID=\"Lib\">"
                                       "<AlwaysSuccess/></BehaviorTree></root>\n";
    std::ofstream(dir + "/main.xml")
        << "<root BTCPP_format=\"4\" main_tree_to_execute=\"Main\">\n"
           "  <include path=\"lib.xml\"/>\n"
           "  <BehaviorTree ID=\"Main\">\n"
           "    <Sequence>\n"
           "      <Script code=\"x := 7\"/>\n"
           "      <SubTree ID=\"Lib\"/>\n"
           "      <SubTree ID=\"Auto\" _autoremap=\"true\"/>\n"
           "    </Sequence>\n"
           "  </BehaviorTree>\n"
           "  <BehaviorTree ID=\"Auto\"><ScriptCondition code=\"x == 7\"/></BehaviorTree>\n"
           "</root>\n";
    auto fact = [](const std::string& name, const std::function<std::string()>& what) {
      std::string out;
      try
      {
        out = what();
      }
      catch(const std::exception& ex)
      {
        out = std::string("refused: ") + ex.what();
      }
      for(auto& c : out)
      {
        c = (c == '\n' || c == '\r') ? ' ' : c;
      }
      std::cout << name << ": " << out.substr(0, 240) << "\n";
    };
    BehaviorTreeFactory factory;
    fact("include and _autoremap", [&] {
      factory.registerBehaviorTreeFromFile(dir + "/main.xml");
      auto tree = factory.createTree("Main");
      return std::string(toStr(tree.tickWhileRunning())) + ", trees " +
             std::to_string(factory.registeredBehaviorTrees().size());
    });
    fact("VerifyXML with two unknown nodes", [&] {
      std::unordered_map<std::string, NodeType> registered;
      for(const auto& [id, manifest] : factory.manifests())
      {
        registered.insert({ id, manifest.type });
      }
      VerifyXML("<root BTCPP_format=\"4\">\n<BehaviorTree ID=\"T\">\n<Sequence>\n<Atc/>\n"
                "<Tca/>\n</Sequence>\n</BehaviorTree>\n</root>\n",
                registered);
      return std::string("accepted");
    });
    fact("registering a file with an unknown node", [&] {
      BehaviorTreeFactory other;
      other.registerBehaviorTreeFromText("<root BTCPP_format=\"4\"><BehaviorTree ID=\"T\">"
                                         "<Atc/></BehaviorTree></root>");
      return std::string("accepted");
    });
    fact("writeTreeXSD", [&] { return writeTreeXSD(factory); });
    fact("writeTreeNodesModelXML", [&] { return writeTreeNodesModelXML(factory, true); });
    fact("WriteTreeToXML", [&] {
      auto tree = factory.createTreeFromText(
          "<root BTCPP_format=\"4\"><BehaviorTree ID=\"W\"><Inverter><AlwaysFailure/>"
          "</Inverter></BehaviorTree></root>");
      return WriteTreeToXML(tree, false, false);
    });
#if __has_include("behaviortree_cpp/loggers/groot2_publisher.h")
    fact("Groot2", [] { return std::string("behaviortree_cpp/loggers/groot2_publisher.h"); });
#endif
    return 0;
  }
  if(argc != 2 && argc != 4)
  {
    std::cerr << "usage: check_export FILE.xml [--script FILE] | --builtins | --version\n";
    return 2;
  }
  const std::string path = argv[1];
  try
  {
    const std::string text = read_file(path);
    if(argc == 4)
    {
      g_tracing = true;
      std::istringstream lines(read_file(argv[3]));
      std::string line;
      while(std::getline(lines, line))
      {
        std::istringstream words(line);
        std::string name, s;
        words >> name;
        while(words >> s)
        {
          g_script[name].push_back(s[0]);
        }
      }
    }
    tinyxml2::XMLDocument doc;
    if(doc.Parse(text.c_str()) != tinyxml2::XML_SUCCESS)
    {
      throw std::runtime_error(std::string("XML: ") + doc.ErrorStr());
    }
    auto* root = doc.RootElement();
    const char* main_attr = root->Attribute("main_tree_to_execute");
    const std::string main_id = main_attr ? main_attr : "";
    std::vector<Model> models;
    if(auto* m = root->FirstChildElement("TreeNodesModel"))
    {
      for(auto* el = m->FirstChildElement(); el; el = el->NextSiblingElement())
      {
        Model model{ el->Name(), el->Attribute("ID") ? el->Attribute("ID") : "", {} };
        for(auto* p = el->FirstChildElement(); p; p = p->NextSiblingElement())
        {
          Port port{ p->Attribute("name") ? p->Attribute("name") : "",
                     p->Attribute("type") ? p->Attribute("type") : "std::string",
                     p->Attribute("default") ? p->Attribute("default") : "", p->Name(),
                     p->Attribute("default") != nullptr };
          model.ports.push_back(port);
        }
        models.push_back(model);
      }
    }
    BehaviorTreeFactory factory;
    int leaves = 0;
    auto blackboard = Blackboard::create();
    for(const auto& model : models)
    {
      const std::vector<Port>* ports = &model.ports;
      if(model.tag == "Condition" || model.tag == "Action")
      {
        TreeNodeManifest manifest;
        manifest.type = model.tag == "Condition" ? NodeType::CONDITION : NodeType::ACTION;
        manifest.registration_ID = model.id;
        manifest.ports = ports_of(model);
        if(model.tag == "Condition")
        {
          factory.registerBuilder(manifest, [ports](const std::string& n, const NodeConfig& c) {
            return std::make_unique<DummyCondition>(n, c, ports);
          });
        }
        else
        {
          factory.registerBuilder(manifest, [ports](const std::string& n, const NodeConfig& c) {
            return std::make_unique<DummyAction>(n, c, ports);
          });
        }
        leaves++;
      }
      else if(model.tag == "SubTree" && model.id == main_id)
      {
        for(const auto& p : model.ports)
        {
          set_typed(blackboard, p);
        }
      }
      else if(model.tag != "SubTree")
      {
        throw std::runtime_error("model <" + model.tag + "> is not a joistbt export's");
      }
    }
    std::unordered_map<std::string, NodeType> registered;
    for(const auto& [id, manifest] : factory.manifests())
    {
      registered.insert({ id, manifest.type });
    }
    VerifyXML(text, registered);
    factory.registerBehaviorTreeFromText(text);
    if(main_id.empty())
    {
      std::cout << "OK " << path << ": verified, a library of "
                << factory.registeredBehaviorTrees().size() << " trees (" << leaves
                << " leaf models)\n";
      return 0;
    }
    auto tree = factory.createTree(main_id, blackboard);
    size_t nodes = 0;
    tree.applyVisitor([&](const TreeNode*) { nodes++; });
    NodeStatus status = NodeStatus::RUNNING;
    int ticks = 0;
    const int max_ticks = g_tracing ? 60 : 1000;
    while(status == NodeStatus::RUNNING && ticks < max_ticks)
    {
      g_tick = ++ticks;
      status = tree.tickExactlyOnce();
    }
    if(g_tracing)
    {
      std::cout << "end " << ticks << " " << (status == NodeStatus::RUNNING ? "R" : letter(status))
                << "\n";
      return 0;
    }
    std::cout << "OK " << path << ": verified, created '" << main_id << "' (" << nodes
              << " nodes, " << leaves << " leaf models), ticked " << ticks << " times: "
              << toStr(status) << "\n";
    return 0;
  }
  catch(const std::exception& ex)
  {
    std::cout << "FAIL " << path << ": " << ex.what() << "\n";
    return 1;
  }
}
