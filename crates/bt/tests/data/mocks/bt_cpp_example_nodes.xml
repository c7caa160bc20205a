<root BTCPP_format="4">
  <!-- The user node of BT.CPP's tutorials t09 and t17 (examples/t09_scripting.cpp). -->
  <TreeNodesModel>
    <Action ID="SaySomething">
      <input_port name="message" type="std::string">What to say</input_port>
    </Action>
  </TreeNodesModel>
</root>
